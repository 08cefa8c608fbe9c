// _wiser: the compiled half of the Python module `wiser` (python/wiser/ is the
// other half): the environment, the vector environment and evaluate() over
// the C++ libraries. Observations leave as numpy arrays that own the C++
// buffers (no copy); the GIL is released while C++ steps, renders or runs an
// evaluation, and taken only around calls into Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "benchmark/evaluation.h"
#include "common/stopwatch.h"
#include "policies/observation_fields.h"
#include "policies/openpi_messages.h"
#include "policies/transport/ndarray.h"
#include "policies/transport/value_json.h"
#include "python/environment.h"
#include "tasks/task_selection.h"

namespace py = pybind11;

namespace wiser::python {
namespace {

using policies::ObservationField;
using ObservationPtr = std::shared_ptr<const policies::Observation>;

std::shared_ptr<const tasks::Catalog> LoadCatalogOrBundled(const std::string& path) {
  return std::make_shared<const tasks::Catalog>(
      tasks::LoadCatalog(path.empty() ? tasks::BundledCatalogPath() : path));
}

std::string Joined(const std::vector<std::string>& items) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : ",") + item;
  return text;
}

std::string ShapeOf(const py::array& a) {
  return policies::ShapeText(std::vector<std::int64_t>(a.shape(), a.shape() + a.ndim()));
}

// A field as a numpy array; borrowed buffers stay owned by the observation,
// which the array's base (`owner`, a capsule) keeps alive.
py::array FieldArray(const ObservationField& f, const py::object& owner) {
  const std::vector<py::ssize_t> shape(f.shape.begin(), f.shape.end());
  if (f.borrowed && owner) {
    return py::array(py::dtype(f.dtype), shape, {}, f.borrowed, owner);
  }
  py::array a(py::dtype(f.dtype), shape);  // a small converted array: copied
  if (f.bytes) std::memcpy(a.mutable_data(), f.Data(), f.bytes);
  return a;
}

py::object FieldValue(const ObservationField& f, const py::object& owner) {
  switch (f.kind) {
    case ObservationField::Kind::kArray:
      return FieldArray(f, owner);
    case ObservationField::Kind::kString:
      return py::str(f.owned);
    case ObservationField::Kind::kInt:
      return py::int_(f.integer);
  }
  return py::none();
}

py::capsule Owner(const ObservationPtr& obs) {
  return py::capsule(new ObservationPtr(obs),
                     [](void* p) { delete static_cast<ObservationPtr*>(p); });
}

py::dict ObservationDict(const Environment& env, const ObservationPtr& obs) {
  py::dict d;
  const py::capsule owner = Owner(obs);
  for (const ObservationField& f : env.Fields(*obs)) d[py::str(f.key)] = FieldValue(f, owner);
  return d;
}

py::dict Info(const Environment& env, const StepResult* step) {
  py::dict info;
  info["task_id"] = env.task().id.ToString();
  info["prompt"] = env.task().instruction;
  info["step"] = step ? step->step : 0;
  info["grasp"] = step ? step->metrics.grasp : false;
  info["reach"] = step ? step->metrics.reach : false;
  info["success"] = step ? step->metrics.success : false;
  info["success_once"] = step ? step->success_once : false;
  info["failure_mode"] = step ? step->failure_mode : std::string();
  info["held_cube"] = step ? step->metrics.held_cube : -1;
  info["tcp_to_goal_m"] = step ? step->metrics.tcp_to_goal_m : 0.0;
  info["cube_to_goal_m"] = step ? step->metrics.cube_to_goal_m : 0.0;
  return info;
}

std::vector<double> ActionVector(const py::handle& action, int size, const std::string& mode) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(action);
  if (!a) {
    throw py::type_error("wiser: action must be a number array of shape (" + std::to_string(size) +
                         ",), got " + std::string(py::str(py::type::of(action).attr("__name__"))));
  }
  if (a.ndim() != 1 || a.shape(0) != size) {
    throw py::value_error("wiser: action must have shape (" + std::to_string(size) +
                          ",) for control_mode '" + mode + "', got " + ShapeOf(a));
  }
  return std::vector<double>(a.data(), a.data() + size);
}

EnvOptions MakeOptions(const std::vector<std::string>& obs, const std::string& control_mode,
                       const std::string& reward_mode, int max_episode_steps, int wrist_size,
                       int physics_version, const std::string& picture_cache,
                       const std::string& robot) {
  EnvOptions o;
  o.observations = obs;
  o.control_mode = control_mode;
  o.reward_mode = ParseRewardMode(reward_mode);
  o.episode_steps = max_episode_steps;
  o.wrist_size = wrist_size;
  o.physics_version = physics_version;
  if (!picture_cache.empty()) o.picture_cache = picture_cache;
  o.robot = robot;
  return o;
}

py::list Spec(const Environment& env) {
  py::list out;
  for (const FieldSpec& f : env.observation_spec()) {
    py::tuple shape(f.shape.size());
    for (size_t i = 0; i < f.shape.size(); ++i) {
      shape[i] = f.shape[i] < 0 ? py::object(py::none()) : py::object(py::int_(f.shape[i]));
    }
    out.append(py::make_tuple(f.key, f.dtype, shape));
  }
  return out;
}

py::tuple StepTuple(const Environment& env, const StepResult& r) {
  return py::make_tuple(ObservationDict(env, r.observation), r.reward, r.terminated, r.truncated,
                        Info(env, &r));
}

// The vector environment's batched observation: one array with a leading
// axis n per key; the point cloud (N varies) as a list of n arrays.
py::dict BatchObservations(VectorEnvironment& venv, const std::vector<ObservationPtr>& obs) {
  py::dict out;
  const int n = venv.size();
  std::vector<std::vector<ObservationField>> fields(n);
  for (int i = 0; i < n; ++i) fields[i] = venv.at(i).Fields(*obs[i]);
  for (size_t k = 0; k < fields[0].size(); ++k) {
    const ObservationField& first = fields[0][k];
    if (first.key.rfind("observation/point_cloud", 0) == 0) {
      py::list items;
      for (int i = 0; i < n; ++i) items.append(FieldArray(fields[i][k], Owner(obs[i])));
      out[py::str(first.key)] = items;
      continue;
    }
    std::vector<py::ssize_t> shape{n};
    shape.insert(shape.end(), first.shape.begin(), first.shape.end());
    py::array batch(py::dtype(first.dtype), shape);
    char* dst = static_cast<char*>(batch.mutable_data());
    for (int i = 0; i < n; ++i) {
      std::memcpy(dst + i * first.bytes, fields[i][k].Data(), first.bytes);
    }
    out[py::str(first.key)] = batch;
  }
  return out;
}

py::dict BatchInfo(VectorEnvironment& venv, const std::vector<const StepResult*>& steps) {
  const int n = venv.size();
  py::array_t<bool> grasp(n), reach(n), success(n), success_once(n);
  py::array_t<int> step(n);
  py::list task_id, prompt, failure_mode;
  for (int i = 0; i < n; ++i) {
    const StepResult* r = steps[i];
    grasp.mutable_at(i) = r && r->metrics.grasp;
    reach.mutable_at(i) = r && r->metrics.reach;
    success.mutable_at(i) = r && r->metrics.success;
    success_once.mutable_at(i) = r && r->success_once;
    step.mutable_at(i) = r ? r->step : 0;
    task_id.append(venv.at(i).task().id.ToString());
    prompt.append(venv.at(i).task().instruction);
    failure_mode.append(r ? r->failure_mode : std::string());
  }
  py::dict info;
  info["task_id"] = task_id;
  info["prompt"] = prompt;
  info["step"] = step;
  info["grasp"] = grasp;
  info["reach"] = reach;
  info["success"] = success;
  info["success_once"] = success_once;
  info["failure_mode"] = failure_mode;
  return info;
}

// A Python policy as a policies::Policy: `make` (called once per worker,
// with the GIL) returns an object whose infer(obs) -> (H, 8) array or
// {"actions": array}; reset(info) is called at each episode start when the
// metadata declares wiser/episode_events, as over the socket. The GIL is
// taken only around the calls into Python.
class PythonPolicy : public policies::Policy {
 public:
  // `make` is shared, not copied: copying a py::object touches its reference
  // count, which needs the GIL, and the runner's workers make policies
  // without it.
  PythonPolicy(const std::shared_ptr<py::object>& make, std::string metadata_json)
      : metadata_json_(std::move(metadata_json)) {
    py::gil_scoped_acquire gil;
    instance_ = (*make)();
  }
  ~PythonPolicy() override {
    py::gil_scoped_acquire gil;
    instance_ = py::object();
  }

  policies::PolicyInfo Start() override {
    info_ = policies::ParseMetadata(transport::JsonToValue(nlohmann::json::parse(metadata_json_)));
    info_.name = "python";
    info_.protocol = "python-in-process/1";
    return info_;
  }

  void BeginEpisode(const policies::EpisodeContext& context) override {
    if (!info_.episode_events) return;
    py::gil_scoped_acquire gil;
    if (!py::hasattr(instance_, "reset")) return;
    py::dict request;
    request["prompt"] = context.task->instruction;
    request["wiser/task_id"] = context.task->id.ToString();
    request["wiser/episode"] = context.episode;
    Call([&] { instance_.attr("reset")(request); });
  }

  policies::ActionChunk Infer(const policies::Observation& observation) override {
    const common::Stopwatch t;
    std::string dtype;
    std::vector<std::int64_t> shape;
    std::string bytes;
    {
      py::gil_scoped_acquire gil;
      py::dict obs;
      for (const ObservationField& f : policies::ObservationFields(observation, info_)) {
        obs[py::str(f.key)] = FieldValue(f, py::object());  // copies: the runner reuses buffers
      }
      Call([&] {
        py::object reply = instance_.attr("infer")(obs);
        if (py::isinstance<py::dict>(reply)) {
          const py::dict d = reply;
          if (!d.contains("actions")) {
            throw policies::PolicyError(policies::ErrorReason::kMissingActions,
                                        "infer: the reply has no 'actions' key");
          }
          reply = d["actions"];
        }
        if (!py::isinstance<py::array>(reply)) {
          throw policies::PolicyError(
              policies::ErrorReason::kBadDtype,
              "infer: actions must be a numpy array (float32 or float64, shape (H, 8)), got " +
                  std::string(py::str(py::type::of(reply).attr("__name__"))));
        }
        const py::array a = py::module_::import("numpy").attr("ascontiguousarray")(reply);
        dtype = py::str(a.dtype().attr("str"));
        for (py::ssize_t i = 0; i < a.ndim(); ++i) shape.push_back(a.shape(i));
        bytes.assign(static_cast<const char*>(a.data()), static_cast<size_t>(a.nbytes()));
      });
    }
    // The socket's own checks and conversion (openpi_messages.h).
    transport::NdArray array;
    array.dtype = dtype;
    array.shape = shape;
    array.data = std::move(bytes);
    transport::Value reply = transport::Value::Map({});
    reply.Set("actions", transport::EncodeNdArray(array));
    const int width =
        tasks::ActionSize(tasks::ParseControlMode(info_.control_mode.value_or("pd_joint_pos")),
                          scenes::RobotByName(observation.robot));
    policies::ActionChunk chunk = policies::DecodeActionReply(reply, width, info_.adapter);
    chunk.latency_ms = t.seconds() * 1e3;
    return chunk;
  }

 private:
  // Runs `body` (with the GIL held); a Python exception becomes server_error
  // with its traceback, as the socket reports a policy that raised.
  template <typename Body>
  void Call(Body body) {
    try {
      body();
    } catch (py::error_already_set& e) {
      throw policies::PolicyError(policies::ErrorReason::kServerError, e.what());
    }
  }

  std::string metadata_json_;
  py::object instance_;
  policies::PolicyInfo info_;
};

py::dict Evaluate(py::object make, const std::string& metadata_json, const std::string& split,
                  const std::vector<std::string>& categories, const std::string& filter, int jobs,
                  const std::string& run_dir, const std::string& label, int rounds,
                  std::uint64_t seed, int replan_steps, const std::string& picture_cache,
                  bool frames, bool videos, const std::string& catalog_path,
                  const std::vector<std::string>& command_line, const std::string& robot) {
  const auto catalog = LoadCatalogOrBundled(catalog_path);
  benchmark::EvaluationConfig c;
  c.command = "evaluate";
  c.policy = "python";
  c.label = label;
  c.split_text = split;
  c.categories_text = Joined(categories);
  c.filter_text = filter;
  c.selection.split = tasks::ParseSplitSelection(split);
  c.selection.categories = categories;
  c.selection.filter = filter;
  c.rounds = rounds;
  c.seed = seed;
  c.replan_steps = replan_steps;
  c.jobs = jobs;
  c.frames = frames;
  c.videos = videos;
  if (!picture_cache.empty()) c.picture_cache = picture_cache;
  c.run_dir = run_dir;
  c.command_line = command_line;
  c.robot = robot;
  tasks::SelectTasks(*catalog, c.selection);  // a bad category or regex: ValueError now
  // Released with the GIL taken, whichever thread drops the last copy.
  const std::shared_ptr<py::object> shared_make(new py::object(std::move(make)), [](py::object* o) {
    py::gil_scoped_acquire gil;
    delete o;
  });
  const policies::PolicyFactory factory = [shared_make, metadata_json] {
    return std::make_unique<PythonPolicy>(shared_make, metadata_json);
  };
  benchmark::EvaluationResult r;
  {
    py::gil_scoped_release release;
    r = benchmark::RunEvaluation(*catalog, c, factory);
  }
  int grasp = 0, reach = 0, success = 0;
  for (const runs::EpisodeRecord& record : r.records) {
    grasp += record.metrics.grasp;
    reach += record.metrics.reach;
    success += record.metrics.success;
  }
  py::dict out;
  out["run_dir"] = run_dir;
  out["label"] = r.label;
  out["planned"] = r.planned;
  out["episodes_run"] = r.episodes_run;
  out["episodes_kept"] = r.episodes_kept;
  out["errors"] = r.folder_errors;
  out["missing"] = r.folder_missing;
  out["stopped"] = r.stopped;
  out["stop_reason"] = r.stop_reason;
  out["grasp"] = grasp;
  out["reach"] = reach;
  out["success"] = success;
  out["episodes"] = static_cast<int>(r.records.size());
  out["exit_code"] = r.ExitCode();
  return out;
}

}  // namespace
}  // namespace wiser::python

PYBIND11_MODULE(_wiser, m) {
  using namespace wiser::python;
  m.doc() = "wiser's C++ core (environments, evaluation); use the `wiser` package";

  m.def("observation_names", &ObservationNames);
  m.attr("LATEST_PHYSICS_VERSION") = wiser::scenes::kLatestPhysicsVersion;
  m.attr("EPISODE_STEPS") = wiser::scenes::kEpisodeSteps;
  m.attr("DEFAULT_OBSERVATIONS") = py::tuple(py::cast(EnvOptions{}.observations));
  m.def(
      "task_ids",
      [](const std::string& split, const std::vector<std::string>& categories,
         const std::string& filter, const std::string& catalog) {
        wiser::tasks::TaskSelection s;
        s.split = wiser::tasks::ParseSplitSelection(split);
        s.categories = categories;
        s.filter = filter;
        std::vector<std::string> ids;
        for (const auto* t : wiser::tasks::SelectTasks(*LoadCatalogOrBundled(catalog), s)) {
          ids.push_back(t->id.ToString());
        }
        return ids;
      },
      py::arg("split"), py::arg("categories"), py::arg("filter"), py::arg("catalog"));

  py::class_<Environment>(m, "Env")
      .def(py::init([](const std::string& task_id, const std::vector<std::string>& obs,
                       const std::string& control_mode, const std::string& reward_mode,
                       int max_episode_steps, int wrist_size, int physics_version,
                       const std::string& picture_cache, const std::string& catalog,
                       const std::string& robot) {
             return std::make_unique<Environment>(
                 LoadCatalogOrBundled(catalog), task_id,
                 MakeOptions(obs, control_mode, reward_mode, max_episode_steps, wrist_size,
                             physics_version, picture_cache, robot));
           }),
           py::arg("task_id"), py::arg("obs"), py::arg("control_mode"), py::arg("reward_mode"),
           py::arg("max_episode_steps"), py::arg("wrist_size"), py::arg("physics_version"),
           py::arg("picture_cache"), py::arg("catalog"), py::arg("robot"))
      .def(
          "reset",
          [](Environment& env, std::uint64_t seed, bool start_noise, int episode) {
            ObservationPtr obs;
            {
              py::gil_scoped_release release;
              obs = env.Reset({seed, start_noise, episode});
            }
            return py::make_tuple(ObservationDict(env, obs), Info(env, nullptr));
          },
          py::arg("seed"), py::arg("start_noise"), py::arg("episode"))
      .def("step",
           [](Environment& env, const py::handle& action) {
             const std::vector<double> a =
                 ActionVector(action, env.control().action_size, env.control().name);
             StepResult r;
             {
               py::gil_scoped_release release;
               r = env.Step(a);
             }
             return StepTuple(env, r);
           })
      .def("render",
           [](Environment& env) {
             auto frame = std::make_shared<wiser::scenes::ImageRgb8>();
             {
               py::gil_scoped_release release;
               *frame = env.RenderFrame();
             }
             auto* keep = new std::shared_ptr<wiser::scenes::ImageRgb8>(frame);
             py::capsule owner(keep, [](void* p) {
               delete static_cast<std::shared_ptr<wiser::scenes::ImageRgb8>*>(p);
             });
             return py::array(py::dtype("|u1"), {frame->height, frame->width, 3}, {},
                              frame->data.data(), owner);
           })
      .def("observation_spec", &Spec)
      .def_property_readonly("action_bounds",
                             [](const Environment& e) { return e.control().bounds; })
      .def_property_readonly("control_mode", [](const Environment& e) { return e.control().name; })
      .def_property_readonly("task_id", [](const Environment& e) { return e.task().id.ToString(); })
      .def_property_readonly("instruction",
                             [](const Environment& e) { return e.task().instruction; })
      .def_property_readonly("max_episode_steps",
                             [](const Environment& e) { return e.options().episode_steps; })
      .def_property_readonly("steps_taken", &Environment::steps_taken)
      .def("_bench_steps", [](Environment& env, const py::handle& action, int steps) {
        // `steps` steps from C++ alone (reset when the episode is over): the
        // figure the Python overhead of `wiser bench env` is measured against.
        const std::vector<double> a =
            ActionVector(action, env.control().action_size, env.control().name);
        py::gil_scoped_release release;
        const wiser::common::Stopwatch t;
        for (int i = 0; i < steps; ++i) {
          if (env.episode_over()) env.Reset();
          env.Step(a);
        }
        return t.seconds();
      });

  py::class_<VectorEnvironment>(m, "VectorEnv")
      .def(py::init([](const std::vector<std::string>& task_ids,
                       const std::vector<std::string>& obs, const std::string& control_mode,
                       const std::string& reward_mode, int max_episode_steps, int wrist_size,
                       int physics_version, const std::string& picture_cache,
                       const std::string& catalog, int threads, const std::string& robot) {
             const EnvOptions options =
                 MakeOptions(obs, control_mode, reward_mode, max_episode_steps, wrist_size,
                             physics_version, picture_cache, robot);
             const auto c = LoadCatalogOrBundled(catalog);
             py::gil_scoped_release release;
             return std::make_unique<VectorEnvironment>(c, task_ids, options, threads);
           }),
           py::arg("task_ids"), py::arg("obs"), py::arg("control_mode"), py::arg("reward_mode"),
           py::arg("max_episode_steps"), py::arg("wrist_size"), py::arg("physics_version"),
           py::arg("picture_cache"), py::arg("catalog"), py::arg("threads"), py::arg("robot"))
      .def_property_readonly("num_envs", &VectorEnvironment::size)
      .def(
          "env", [](VectorEnvironment& v, int i) -> Environment& { return v.at(i); },
          py::return_value_policy::reference_internal)
      .def("reset",
           [](VectorEnvironment& v, const std::vector<std::uint64_t>& seeds, bool start_noise) {
             std::vector<ResetOptions> resets;
             for (const std::uint64_t s : seeds) resets.push_back({s, start_noise, 0});
             std::vector<ObservationPtr> obs;
             {
               py::gil_scoped_release release;
               obs = v.Reset(resets);
             }
             return py::make_tuple(BatchObservations(v, obs),
                                   BatchInfo(v, std::vector<const StepResult*>(v.size())));
           })
      .def("step", [](VectorEnvironment& v, const py::handle& actions) {
        const int n = v.size();
        const int size = v.at(0).control().action_size;
        const auto a =
            py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(actions);
        if (!a || a.ndim() != 2 || a.shape(0) != n || a.shape(1) != size) {
          throw py::value_error("wiser.VectorEnv: actions must have shape (" + std::to_string(n) +
                                ", " + std::to_string(size) + ") for control_mode '" +
                                v.at(0).control().name + "', got " +
                                (a ? ShapeOf(a) : std::string("a non-array")));
        }
        std::vector<std::vector<double>> rows(n);
        for (int i = 0; i < n; ++i) rows[i].assign(a.data(i, 0), a.data(i, 0) + size);
        std::vector<StepResult> results;
        {
          py::gil_scoped_release release;
          results = v.Step(rows);
        }
        std::vector<ObservationPtr> obs;
        std::vector<const StepResult*> steps;
        py::array_t<double> reward(n);
        py::array_t<bool> terminated(n), truncated(n);
        for (int i = 0; i < n; ++i) {
          obs.push_back(results[i].observation);
          const bool reset = results[i].step == 0;  // auto-reset this step
          steps.push_back(reset ? nullptr : &results[i]);
          reward.mutable_at(i) = results[i].reward;
          terminated.mutable_at(i) = results[i].terminated;
          truncated.mutable_at(i) = results[i].truncated;
        }
        return py::make_tuple(BatchObservations(v, obs), reward, terminated, truncated,
                              BatchInfo(v, steps));
      });

  m.def("evaluate", &Evaluate, py::arg("make_policy"), py::arg("metadata_json"), py::arg("split"),
        py::arg("categories"), py::arg("filter"), py::arg("jobs"), py::arg("run_dir"),
        py::arg("label"), py::arg("rounds"), py::arg("seed"), py::arg("replan_steps"),
        py::arg("picture_cache"), py::arg("frames"), py::arg("videos"), py::arg("catalog"),
        py::arg("command_line"), py::arg("robot"));
}
