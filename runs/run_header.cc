#include "runs/run_header.h"

#include "common/digest.h"
#include "runs/json_fields.h"

namespace wiser::runs {
namespace {

std::array<int, 2> Camera(const FieldReader& cameras, const char* key,
                          std::array<int, 2> fallback) {
  if (!cameras.Has(key)) return fallback;
  const auto size = cameras.Required<std::vector<int>>(key);
  if (size.size() != 2) cameras.Fail("'" + std::string(key) + "' must be [width, height]");
  return {size[0], size[1]};
}

}  // namespace

nlohmann::json RunConfig::ToJson() const {
  nlohmann::json j = {{"policy", policy},
                      {"label", label},
                      {"catalog_version", catalog_version},
                      {"selection",
                       {{"split", selection.split},
                        {"categories", selection.categories},
                        {"filter", selection.filter}}},
                      {"rounds", rounds},
                      {"seed", seed},
                      {"replan_steps_flag", replan_steps_flag},
                      {"episode_steps", episode_steps},
                      {"cameras", {{"main", main_camera}, {"wrist", wrist_camera}}},
                      {"physics_version", physics_version},
                      {"shard", shard}};
  // Written when given, so the headers of runs made before the flags read back
  // as they were (and so a Panda run's robot, the default).
  if (robot != "panda") j["robot"] = robot;
  if (!control_mode_flag.empty()) j["control_mode_flag"] = control_mode_flag;
  if (!adapter_flags.empty()) j["adapter_flags"] = adapter_flags;
  AddRest(extra, &j);
  return j;
}

RunConfig RunConfig::FromJson(const nlohmann::json& json, const std::string& where) {
  const FieldReader f(json, where);
  RunConfig c;
  c.policy = f.Optional<std::string>("policy", "");
  c.label = f.Optional<std::string>("label", "");
  c.catalog_version = f.Optional<std::string>("catalog_version", "");
  if (f.Has("selection")) {
    const FieldReader s = f.Object("selection");
    c.selection.split = s.Optional<std::string>("split", "");
    c.selection.categories = s.Optional<std::string>("categories", "");
    c.selection.filter = s.Optional<std::string>("filter", "");
  }
  c.rounds = f.Optional<int>("rounds", 1);
  c.seed = f.Optional<std::uint64_t>("seed", 0);
  c.replan_steps_flag = f.Optional<int>("replan_steps_flag", 0);
  c.control_mode_flag = f.Optional<std::string>("control_mode_flag", "");
  c.episode_steps = f.Optional<int>("episode_steps", 120);
  if (f.Has("cameras")) {
    const FieldReader cameras = f.Object("cameras");
    c.main_camera = Camera(cameras, "main", c.main_camera);
    c.wrist_camera = Camera(cameras, "wrist", c.wrist_camera);
  }
  // Runs made before the physics version was recorded used version 1.
  c.physics_version = f.Optional<int>("physics_version", 1);
  c.robot = f.Optional<std::string>("robot", "panda");
  c.shard = f.Optional<std::string>("shard", "0/1");
  c.adapter_flags = f.Optional<nlohmann::json>("adapter_flags", nlohmann::json::object());
  c.extra = f.Rest({"policy", "label", "catalog_version", "selection", "rounds", "seed",
                    "replan_steps_flag", "control_mode_flag", "episode_steps", "cameras",
                    "physics_version", "robot", "shard", "adapter_flags"});
  return c;
}

nlohmann::json RunOperational::ToJson() const {
  nlohmann::json j = {{"endpoint", endpoint},
                      {"jobs", jobs},
                      {"step_timeout_s", step_timeout_s},
                      {"connect_timeout_s", connect_timeout_s},
                      {"max_message_mb", max_message_mb},
                      {"on_error", on_error},
                      {"retry_errors", retry_errors},
                      {"fail_fast", fail_fast},
                      {"videos", videos},
                      {"frames", frames},
                      {"picture_cache", picture_cache}};
  AddRest(extra, &j);
  return j;
}

RunOperational RunOperational::FromJson(const nlohmann::json& json, const std::string& where) {
  const FieldReader f(json, where);
  RunOperational o;
  o.endpoint = f.Optional<std::string>("endpoint", "");
  o.jobs = f.Optional<int>("jobs", 1);
  o.step_timeout_s = f.Number("step_timeout_s", o.step_timeout_s);
  o.connect_timeout_s = f.Number("connect_timeout_s", o.connect_timeout_s);
  o.max_message_mb = f.Optional<int>("max_message_mb", o.max_message_mb);
  o.on_error = f.Optional<std::string>("on_error", o.on_error);
  o.retry_errors = f.Optional<bool>("retry_errors", o.retry_errors);
  o.fail_fast = f.Optional<int>("fail_fast", o.fail_fast);
  o.videos = f.Optional<bool>("videos", o.videos);
  o.frames = f.Optional<bool>("frames", o.frames);
  o.picture_cache = f.Optional<std::string>("picture_cache", "");
  o.extra = f.Rest({"endpoint", "jobs", "step_timeout_s", "connect_timeout_s", "max_message_mb",
                    "on_error", "retry_errors", "fail_fast", "videos", "frames", "picture_cache"});
  return o;
}

nlohmann::json RunContext::ToJson() const {
  nlohmann::json j = {{"wiser_version", wiser_version},
                      {"git_revision", git_revision},
                      {"build_type", build_type},
                      {"compiler", compiler},
                      {"libraries", libraries},
                      {"date", date},
                      {"host", host},
                      {"command_line", command_line}};
  if (planned_episodes >= 0) j["planned_episodes"] = planned_episodes;
  if (replan_steps) j["replan_steps"] = *replan_steps;
  if (control_mode) j["control_mode"] = *control_mode;
  if (!robot_urdf_sha256.empty()) j["robot_urdf_sha256"] = robot_urdf_sha256;
  if (!policy.is_null()) j["policy"] = policy;
  if (!gl_renderer.empty()) j["gl_renderer"] = gl_renderer;
  if (!protocol.empty()) j["protocol"] = protocol;
  if (!resumed_at.empty()) j["resumed_at"] = resumed_at;
  if (!merged_from.is_null()) j["merged_from"] = merged_from;
  if (upgraded_from_schema_version > 0) {
    j["upgraded_from_schema_version"] = upgraded_from_schema_version;
  }
  AddRest(extra, &j);
  return j;
}

RunContext RunContext::FromJson(const nlohmann::json& json, const std::string& where) {
  const FieldReader f(json, where);
  RunContext c;
  c.wiser_version = f.Optional<std::string>("wiser_version", "");
  c.git_revision = f.Optional<std::string>("git_revision", "");
  c.build_type = f.Optional<std::string>("build_type", "");
  c.compiler = f.Optional<std::string>("compiler", "");
  if (f.Has("libraries")) c.libraries = f.Raw("libraries");
  c.date = f.Optional<std::string>("date", "");
  c.host = f.Optional<std::string>("host", "");
  c.command_line = f.Optional<std::vector<std::string>>("command_line", {});
  c.planned_episodes = f.Optional<int>("planned_episodes", -1);
  c.replan_steps = f.Maybe<int>("replan_steps");
  c.control_mode = f.Maybe<std::string>("control_mode");
  c.robot_urdf_sha256 = f.Optional<std::string>("robot_urdf_sha256", "");
  if (f.Has("policy")) c.policy = f.Raw("policy");
  c.gl_renderer = f.Optional<std::string>("gl_renderer", "");
  c.protocol = f.Optional<std::string>("protocol", "");
  c.resumed_at = f.Optional<std::vector<std::string>>("resumed_at", {});
  if (f.Has("merged_from")) c.merged_from = f.Raw("merged_from");
  c.upgraded_from_schema_version = f.Optional<int>("upgraded_from_schema_version", 0);
  c.extra = f.Rest({"wiser_version", "git_revision", "build_type", "compiler", "libraries", "date",
                    "host", "command_line", "planned_episodes", "replan_steps", "control_mode",
                    "robot_urdf_sha256", "policy", "gl_renderer", "protocol", "resumed_at",
                    "merged_from", "upgraded_from_schema_version"});
  return c;
}

nlohmann::json PolicyIdentity::Content() const {
  return {{"kind", kind},
          {"name", name},
          {"protocol", protocol},
          {"metadata", metadata},
          {"parameters", parameters},
          {"weights", weights}};
}

void PolicyIdentity::Seal() { digest = common::Sha256Digest(CanonicalJson(Content())); }

nlohmann::json PolicyIdentity::ToJson() const {
  nlohmann::json j = Content();
  j["digest"] = digest;
  return j;
}

PolicyIdentity PolicyIdentity::FromJson(const nlohmann::json& json, const std::string& where) {
  const FieldReader f(json, where);
  PolicyIdentity p;
  p.kind = f.Optional<std::string>("kind", "");
  p.name = f.Optional<std::string>("name", "");
  p.protocol = f.Optional<std::string>("protocol", "");
  if (f.Has("metadata")) p.metadata = f.Raw("metadata");
  if (f.Has("parameters")) p.parameters = f.Raw("parameters");
  if (f.Has("weights")) p.weights = f.Raw("weights");
  p.digest = f.Required<std::string>("digest");
  return p;
}

nlohmann::json IdentityChange::ToJson() const {
  return {{"date", date},
          {"from_digest", from_digest},
          {"to_digest", to_digest},
          {"differences", differences},
          {"episodes_before", episodes_before}};
}

IdentityChange IdentityChange::FromJson(const nlohmann::json& json, const std::string& where) {
  const FieldReader f(json, where);
  IdentityChange c;
  c.date = f.Optional<std::string>("date", "");
  c.from_digest = f.Optional<std::string>("from_digest", "");
  c.to_digest = f.Optional<std::string>("to_digest", "");
  c.differences = f.Optional<std::vector<std::string>>("differences", {});
  c.episodes_before = f.Optional<int>("episodes_before", 0);
  return c;
}

std::string RunHeader::ControlMode() const {
  return context.control_mode ? *context.control_mode : "pd_joint_pos";
}

nlohmann::json RunHeader::ToJson() const {
  nlohmann::json j = {{"schema_version", kRunSchemaVersion},
                      {"config", config.ToJson()},
                      {"operational", operational.ToJson()},
                      {"context", context.ToJson()}};
  if (identity) j["identity"] = identity->ToJson();
  if (!identity_changes.empty()) {
    nlohmann::json changes = nlohmann::json::array();
    for (const IdentityChange& c : identity_changes) changes.push_back(c.ToJson());
    j["identity_changes"] = std::move(changes);
  }
  AddRest(extra, &j);
  return j;
}

RunHeader RunHeader::FromJson(const nlohmann::json& json, const std::string& where) {
  if (!json.is_object()) throw std::runtime_error(where + ": run.json is not a JSON object");
  const nlohmann::json schema = json.value("schema_version", nlohmann::json());
  if (!schema.is_number_integer() || schema.get<int>() < kOldestRunSchemaVersion ||
      schema.get<int>() > kRunSchemaVersion) {
    throw std::runtime_error(where + ": run.json schema_version " +
                             (schema.is_null() ? std::string("(absent)") : CanonicalJson(schema)) +
                             " is not supported; this wiser reads versions " +
                             std::to_string(kOldestRunSchemaVersion) + " to " +
                             std::to_string(kRunSchemaVersion));
  }
  const FieldReader f(json, where + ": run.json");
  RunHeader h;
  h.schema_version = schema.get<int>();
  h.config = RunConfig::FromJson(f.Raw("config"), where + ": run.json config");
  h.operational = RunOperational::FromJson(f.Raw("operational"), where + ": run.json operational");
  h.context = RunContext::FromJson(f.Raw("context"), where + ": run.json context");
  if (f.Has("identity")) {
    h.identity = PolicyIdentity::FromJson(f.Raw("identity"), where + ": run.json identity");
  }
  if (f.Has("identity_changes")) {
    const nlohmann::json& changes = f.Raw("identity_changes");
    if (!changes.is_array()) f.Fail("'identity_changes' must be a list");
    for (size_t i = 0; i < changes.size(); ++i) {
      h.identity_changes.push_back(IdentityChange::FromJson(
          changes[i], where + ": run.json identity_changes " + std::to_string(i)));
    }
  }
  h.extra = f.Rest(
      {"schema_version", "config", "operational", "context", "identity", "identity_changes"});
  return h;
}

}  // namespace wiser::runs
