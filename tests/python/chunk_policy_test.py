#!/usr/bin/python3
"""The learned-policy path a user walks, in miniature: demonstrations -> training -> policy
server -> `wiser eval` over the socket -> `wiser replay`.

  wiser demos (one train task, 6 trajectories) -> train.py on two of them, one step (twice: the
  checkpoints must be identical) -> serve.py -> wiser eval one episode -> wiser replay verifies it.
  The frozen-text-encoder variant (configs/mini.json) is exercised with a stand-in TorchScript
  module that has wiser-mini's interface (encode_text: List[str] -> [N, D]): one step, served,
  one query. Also: a bad configuration key and a cache made for other sizes are refused with clear
  messages; the images the cache inflates with libdeflate are h5py's, byte for byte;
  and the demonstrations are exactly what wiser eval shows a policy: replaying a recorded
  trajectory over the socket, every query's images and state equal the recorded frame's, and the
  run ends in the recorded final state.

usage: chunk_policy_test.py WISER_BINARY WORK_DIR
"""
import json
import os
import shutil
import sys
import threading

import h5py
import numpy as np

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_support import (EXAMPLES, HERE, PYTHON, ROOT, Background, Checks,  # noqa: E402
                          read_episodes, run)

sys.path.insert(0, os.path.join(EXAMPLES, ".."))
import wiser_policy  # noqa: E402

RUN_S = 300
POLICY = os.path.join(EXAMPLES, "chunk_policy")
TRAIN = [PYTHON, os.path.join(POLICY, "train.py")]
CONFIG = os.path.join(POLICY, "configs", "scratch.json")
TASK = r"^train/country/4$"

wiser, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
pictures = os.path.join(work, "pictures")
demos = os.path.join(work, "demos")
check = Checks()


def tail(text, n=1200):
    return (text or "")[-n:].replace("\n", "\n     ")


code, err, took = run([wiser, "demos", "--out", demos, "--split", "train", "--filter", TASK,
                       "--picture-cache", pictures, "--jobs", "2"], RUN_S)
check(code == 0, f"wiser demos: one train task's 6 trajectories ({took:.0f} s)", tail(err))

# One step on two trajectories. data.val_episodes [] keeps every start available for training.
tiny = ["--set", "train.steps=1", "--set", "data.trajectories=2", "--set", "data.val_episodes=[]",
        "--set", "train.threads=1", "--set", "name=chunk-policy-test"]
outs = [os.path.join(work, f"policy{i}") for i in (1, 2)]
for out in outs:
    # The configuration named relative to the working directory: the manifest records it whole.
    code, err, took = run(TRAIN + ["--demos", demos, "--config", os.path.relpath(CONFIG), "--out",
                                   out] + tiny, RUN_S)
    check(code == 0, f"train.py: one step on two demonstrations ({took:.0f} s)", tail(err))
check("warming up for 0 steps instead" in err,
      "a warm-up longer than the run is shortened, and train.py says so", tail(err))
manifest_path = os.path.join(outs[0], "manifest.json")
manifest = json.load(open(manifest_path)) if os.path.exists(manifest_path) else {}
check(manifest.get("data", {}).get("train_trajectories") == 2, "manifest: two trajectories",
      json.dumps(manifest.get("data")))
check(len(manifest.get("data", {}).get("source_digest", "")) == 64, "manifest: data digest")
check(manifest.get("seed") == 0 and manifest.get("config", {}).get("train", {}).get("steps") == 1,
      "manifest: seed and resolved configuration")
command = manifest.get("command", [])
check("--config" in command and os.path.isabs(command[command.index("--config") + 1])
      and manifest.get("warmup_steps_used") == 0,
      "manifest: the configuration's absolute path and the warm-up used", str(command))
sums = [json.load(open(os.path.join(o, "manifest.json")))["checkpoint"]["sha256"]
        if os.path.exists(os.path.join(o, "manifest.json")) else o for o in outs]
check(sums[0] == sums[1], "same configuration and seed: identical checkpoints", str(sums))
log_path = os.path.join(outs[0], "train_log.jsonl")
rows = [json.loads(l) for l in open(log_path)] if os.path.exists(log_path) else []
check(len(rows) == 1 and rows[0]["step"] == 1 and rows[0]["loss"] > 0, "train_log: one step",
      str(rows))

# Refusals with messages that say what is wrong.
code, err, _ = run(TRAIN + ["--demos", demos, "--out", os.path.join(work, "bad"), "--set",
                            "train.stepz=1"], 60)
check(code == 2 and "unknown key 'train.stepz'" in err and "steps" in err,
      "bad configuration key: exit 2 naming the key and the valid ones", tail(err))
cache = os.path.join(demos, "cache-chunk-policy-56x112-32x32")
code, err, _ = run(TRAIN + ["--demos", demos, "--out", os.path.join(work, "bad"), "--cache", cache,
                            "--set", "data.wrist_size=[64,64]", "--set", "train.steps=1"], RUN_S)
check(code == 1 and "holds a cache of other demonstrations or sizes" in err and "wrist_size" in err,
      "a cache of other sizes is refused, naming what differs", tail(err))
code, err, _ = run(TRAIN + ["--demos", os.path.join(work, "nothing"), "--out",
                            os.path.join(work, "bad")], 60)
check(code == 1 and "no index.json" in err and "wiser demos --out" in err,
      "missing demonstrations: the message says how to make them", tail(err))

# Serve the checkpoint, evaluate one episode over the socket, replay the run.
server = Background([PYTHON, os.path.join(POLICY, "serve.py"), "--checkpoint",
                     os.path.join(outs[0], "policy.pt"), "--port", "0"], "serve.py")
port = server.port(120)
check(port is not None, "serve.py prints its port", server.stderr())
run_dir = os.path.join(work, "run")
if port is not None:
    code, err, took = run([wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "train",
                           "--filter", TASK, "--picture-cache", pictures, "--frames=false",
                           "--run-dir", run_dir], RUN_S)
    check(code == 0, f"wiser eval over the socket: one episode ({took:.0f} s)", tail(err))
server.stop()
records = read_episodes(run_dir)
check(len(records) == 1 and records[0].get("outcome") in ("success", "failure"),
      "one episode, ended without a protocol error",
      json.dumps([(r.get("outcome"), r.get("reason"), r.get("detail")) for r in records]))
replan = json.load(open(CONFIG))["serve"]["replan_steps"]
if records:
    queries = records[0].get("queries", [])
    check([q["step"] for q in queries] == list(range(0, 120, replan)) and
          all(q["rows"] == 20 for q in queries),
          f"queries every {replan} steps, 20-row chunks",
          str([(q["step"], q["rows"]) for q in queries]))
    check(len(records[0].get("actions", [])) == 120 and
          all(a[7] in (-1.0, 1.0) for a in records[0]["actions"]),
          "120 executed actions, gripper commands exactly +1 or -1")
run_json = os.path.join(run_dir, "run.json")
context = json.load(open(run_json)).get("context", {}) if os.path.exists(run_json) else {}
metadata = context.get("policy", {}).get("metadata", {})
check(metadata.get("policy") == "chunk-policy-test" and
      metadata.get("checkpoint") == "sha256:" + sums[0] and
      metadata.get("compares_with") == "VLA",
      "the run records the policy's name, checkpoint digest and counterpart (compares_with)", json.dumps(metadata))
code, err, _ = run([wiser, "replay", run_dir, "--picture-cache", pictures], RUN_S)
check(code == 0, "wiser replay verifies the run", tail(err))

# The frozen-encoder variant, with a stand-in for wiser-mini's TorchScript text tower.
stand_in = os.path.join(work, "stand_in_text.pt")
code, err, _ = run([PYTHON, os.path.join(HERE, "stand_in_text_encoder.py"), stand_in], 120)
check(code == 0, "stand-in text encoder exported", tail(err))
mini_out = os.path.join(work, "policy-mini")
code, err, took = run(TRAIN + ["--demos", demos, "--config", os.path.join(POLICY, "configs",
                                                                          "mini.json"),
                               "--out", mini_out, "--set", f"mini.model={stand_in}"] + tiny, RUN_S)
check(code == 0, f"train.py, frozen text encoder: one step ({took:.0f} s)", tail(err))
mini_manifest = os.path.join(mini_out, "manifest.json")
if os.path.exists(mini_manifest):
    encoder = json.load(open(mini_manifest))["text_encoder"]
    check(encoder["kind"] == "mini" and len(encoder["model_sha256"] or "") == 64,
          "manifest names the frozen encoder and its digest", json.dumps(encoder))
server = Background([PYTHON, os.path.join(POLICY, "serve.py"), "--checkpoint",
                     os.path.join(mini_out, "policy.pt"), "--port", "0"], "serve.py mini")
port = server.port(120)
if check(port is not None, "serve.py (frozen text encoder) prints its port", server.stderr()):
    try:
        with wiser_policy.PolicyClient(f"ws://127.0.0.1:{port}", timeout=60) as client:
            actions = wiser_policy.check_reply(
                client.infer(wiser_policy.example_observation(client.metadata)))
        check(actions.shape == (20, 8) and client.metadata.get("variant") == "text encoder mini",
              "frozen text encoder: a 20-row chunk", f"{actions.shape}, {client.metadata}")
    except Exception as error:  # noqa: BLE001 -- any failure is this check's failure
        check(False, "frozen text encoder: a 20-row chunk", repr(error))
server.stop()
code, err, _ = run(TRAIN + ["--demos", demos, "--config", os.path.join(POLICY, "configs",
                                                                       "mini.json"),
                            "--out", os.path.join(work, "bad"),
                            "--set", "mini.model=/nonexistent/wiser_mini.pt"] + tiny, RUN_S)
check(code == 1 and "/nonexistent/wiser_mini.pt does not exist" in err,
      "a missing frozen encoder is named", tail(err))


class DemoReplay(wiser_policy.BasePolicy):
    """Answers with a recorded trajectory's actions and keeps every observation it is sent."""

    def __init__(self, actions, replan_steps):
        super().__init__({"replan_steps": replan_steps})
        self.actions, self.replan_steps, self.seen = actions, replan_steps, []

    def infer(self, obs):
        step = int(obs["wiser/step"])
        self.seen.append(obs)
        return {"actions": self.actions[step:step + self.replan_steps]}


# Episode 0 of a task starts from the reset pose, as every evaluation episode does.
with h5py.File(os.path.join(demos, "country_train.h5"), "r") as f:
    g = f["task_04_start_0"]
    demo = {k: g[k][()] for k in ("main_rgb", "wrist_rgb", "joint_positions", "actions")}
    demo_hash, demo_instruction = g.attrs["final_state_hash"], g.attrs["instruction"]
    # The cache reads the images through libdeflate: the same bytes as h5py's own read.
    sys.path[:0] = [POLICY, ROOT]  # the chunk policy's modules, and the mini package they use
    import data as chunk_data  # noqa: E402
    inflater = chunk_data._Inflater()
    check(inflater.lib is not None, "libdeflate found (scripts/install-deps.sh: libdeflate-dev)")
    for name in ("main_rgb", "wrist_rgb"):
        check(np.array_equal(inflater.read(g[name]), demo[name]),
              f"{name} inflated by libdeflate equals h5py's read, byte for byte")
replay = DemoReplay(demo["actions"], 7)  # 7: queries at steps that are not chunk-aligned
# A factory that returns this instance, so that its record of the observations is the one read
# below (an instance would be copied for the connection).
server = wiser_policy.PolicyServer(lambda: replay, "127.0.0.1", 0)
ready = threading.Event()
thread = threading.Thread(target=server.run, args=(ready.set,), daemon=True)
thread.start()
ready.wait(30)
replay_dir = os.path.join(work, "demo-replay")
code, err, _ = run([wiser, "eval", "--policy", f"ws://127.0.0.1:{server.port}", "--split", "train",
                    "--filter", TASK, "--picture-cache", pictures, "--frames=false",
                    "--run-dir", replay_dir], RUN_S)
server.stop()
thread.join(10)
check(code == 0, "demonstration replayed over the socket", tail(err))
steps = [int(o["wiser/step"]) for o in replay.seen]
check(steps == list(range(0, 120, 7)), "queries at steps 0, 7, 14, ...", str(steps))
for key, name in (("observation/image", "main_rgb"), ("observation/wrist_image", "wrist_rgb")):
    bad = [s for s, o in zip(steps, replay.seen) if not np.array_equal(o[key], demo[name][s])]
    check(not bad, f"{key} at each query equals the recorded {name}[step]",
          f"differs at steps {bad[:5]}")
bad = [s for s, o in zip(steps, replay.seen)
       if not np.array_equal(o["observation/state"], demo["joint_positions"][s].astype(np.float32))]
check(not bad, "observation/state equals the recorded joint_positions[step] (as float32)",
      f"differs at steps {bad[:5]}")
check(all(o["prompt"] == demo_instruction for o in replay.seen), "prompt is the instruction")
records = read_episodes(replay_dir)
check(len(records) == 1 and records[0]["final_state_hash"] == demo_hash and
      records[0]["outcome"] == "success", "the replay ends in the recorded final state, successful",
      json.dumps([(r.get("outcome"), r.get("final_state_hash"), demo_hash) for r in records]))
check.finish()
