"""Run folders end to end with the built-in expert: resume after kill -9,
sharding + merge, SLURM shards, config mismatch refusals, replay verification.

usage: run_folder_test.py WISER WORK_DIR
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import unittest

WISER = sys.argv[1]
WORK = sys.argv[2]
FIXTURES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures")
# Six test tasks of one scene: small enough for CI, enough to interrupt.
SELECTION = ["--split", "test", "--filter", "^test/animal/([0-5])$"]


def common(work):
    return SELECTION + ["--picture-cache", os.path.join(WORK, "pictures"), "--frames=false"]


def run(args, check=True, env=None, timeout=300):
    p = subprocess.run([WISER] + args, capture_output=True, text=True, env=env, timeout=timeout)
    if check and p.returncode != 0:
        raise AssertionError("wiser %s failed (%d):\n%s\n%s" % (" ".join(args), p.returncode,
                                                               p.stdout, p.stderr))
    return p


def read_text(path):
    with open(path) as f:
        return f.read()


def read_json(path):
    return json.loads(read_text(path))


def records(run_dir):
    with open(os.path.join(run_dir, "episodes.jsonl")) as f:
        return [json.loads(line) for line in f]


def results(run_dir):
    """Per episode, every field that defines the result (no timings)."""
    out = {}
    for r in records(run_dir):
        r = dict(r)
        r.pop("timing", None)
        r["queries"] = [{"step": q["step"], "rows": q["rows"]} for q in r["queries"]]
        out[(r["task_id"], r["episode"])] = r
    return out


class RunFolderTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(WORK)
        cls.full = os.path.join(WORK, "full")
        p = run(["eval", "--policy", "expert", "--run-dir", cls.full] + common(WORK))
        cls.full_stdout = p.stdout

    def test_full_run_records_every_episode_with_success(self):
        got = records(self.full)
        self.assertEqual(len(got), 6)
        self.assertEqual(sorted(r["task_id"] for r in got),
                         ["test/animal/%d" % i for i in range(6)])
        for r in got:
            self.assertEqual(r["outcome"], "success", r["task_id"])
            self.assertEqual(len(r["actions"]), 120)
            self.assertEqual(r["replan_steps"], 20)
            self.assertEqual([q["step"] for q in r["queries"]], [0, 20, 40, 60, 80, 100])
            self.assertEqual(len(r["metrics"]["step_flags"]["success"]), 120)
        header = read_json(os.path.join(self.full, "run.json"))
        self.assertEqual(header["schema_version"], 2)
        self.assertEqual(header["context"]["replan_steps"], 20)
        for key in ("wiser_version", "git_revision", "compiler", "libraries", "gl_renderer",
                    "date", "host", "policy"):
            self.assertIn(key, header["context"])
        self.assertIn("| test  |        6 | 1.000 (6/6) | 1.000 (6/6) | 1.000 (6/6) |      0 |",
                      self.full_stdout)

    def test_rerun_of_a_finished_run_runs_nothing(self):
        p = run(["eval", "--policy", "expert", "--run-dir", self.full] + common(WORK))
        self.assertIn("6 already in", p.stderr)
        self.assertIn("0 to run", p.stderr)
        self.assertEqual(len(records(self.full)), 6)

    def test_kill_9_then_resume_equals_the_uninterrupted_run(self):
        d = os.path.join(WORK, "killed")
        proc = subprocess.Popen([WISER, "eval", "--policy", "expert", "--run-dir", d] + common(WORK),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        path = os.path.join(d, "episodes.jsonl")
        deadline = time.time() + 120
        while time.time() < deadline:
            if os.path.exists(path) and read_text(path).count("\n") >= 2:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        n_before = read_text(path).count("\n")
        self.assertGreaterEqual(n_before, 2)
        self.assertLess(n_before, 6, "the run finished before it could be killed")
        # A torn tail (as a crash mid-write would leave) is dropped on resume.
        with open(path, "a") as f:
            f.write('{"task_id": "test/animal/5", "epis')
        p = run(["eval", "--policy", "expert", "--run-dir", d] + common(WORK))
        self.assertIn("%d already in" % n_before, p.stderr)
        self.assertEqual(results(d), results(self.full))

    def test_three_shards_merged_equal_the_unsharded_run(self):
        dirs = []
        for i in range(3):
            d = os.path.join(WORK, "shard%d" % i)
            run(["eval", "--policy", "expert", "--run-dir", d, "--shard", "%d/3" % i] +
                common(WORK))
            self.assertEqual(len(records(d)), 2)
            dirs.append(d)
        merged = os.path.join(WORK, "merged")
        run(["merge", "--run-dir", merged] + dirs)
        self.assertEqual(results(merged), results(self.full))
        full_config = read_json(os.path.join(self.full, "run.json"))["config"]
        merged_config = read_json(os.path.join(merged, "run.json"))["config"]
        self.assertEqual(merged_config, full_config)
        # --out, the former name of --run-dir, still works, and says so.
        merged_out = os.path.join(WORK, "merged_out")
        p = run(["merge", "--out", merged_out] + dirs)
        self.assertIn("--out is deprecated; use --run-dir", p.stderr)
        self.assertEqual(results(merged_out), results(self.full))
        # A missing shard is refused.
        p = run(["merge", "--run-dir", os.path.join(WORK, "merged2")] + dirs[:2], check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("shards 2 of 3 are missing", p.stderr)

    def test_slurm_array_variables_pick_the_shard(self):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID="1", SLURM_ARRAY_TASK_COUNT="3")
        d = os.path.join(WORK, "slurm1")
        run(["eval", "--policy", "expert", "--run-dir", d] + common(WORK), env=env)
        self.assertEqual(read_json(os.path.join(d, "run.json"))["config"]["shard"], "1/3")
        self.assertEqual(sorted(r["task_id"] for r in records(d)),
                         ["test/animal/1", "test/animal/4"])

    def test_shards_of_different_configs_are_not_merged(self):
        a = os.path.join(WORK, "cfg_a")
        b = os.path.join(WORK, "cfg_b")
        run(["eval", "--policy", "expert", "--run-dir", a, "--shard", "0/2"] + common(WORK))
        run(["eval", "--policy", "expert", "--run-dir", b, "--shard", "1/2", "--replan-steps", "10"]
            + common(WORK))
        p = run(["merge", "--run-dir", os.path.join(WORK, "cfg_merged"), a, b], check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("config.replan_steps_flag: 10 vs 0", p.stderr)

    def test_a_different_config_on_an_existing_folder_is_refused(self):
        p = run(["eval", "--policy", "expert", "--run-dir", self.full, "--rounds", "2"] +
                common(WORK), check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("different config", p.stderr)
        self.assertIn("config.rounds: 1 vs 2", p.stderr)

    def test_replay_verifies_and_catches_a_tampered_action(self):
        p = run(["replay", self.full, "--picture-cache", os.path.join(WORK, "pictures")])
        self.assertIn("6 episodes, 6 verified, 0 mismatched", p.stdout)
        verdict = read_json(os.path.join(self.full, "replay.json"))
        self.assertEqual(verdict["verdict"], "verified")
        tampered = os.path.join(WORK, "tampered")
        shutil.copytree(self.full, tampered)
        rs = records(tampered)
        rs[3]["actions"][40][0] += 0.3
        with open(os.path.join(tampered, "episodes.jsonl"), "w") as f:
            for r in rs:
                f.write(json.dumps(r) + "\n")
        p = run(["replay", tampered, "--picture-cache", os.path.join(WORK, "pictures")],
                check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("5 verified, 1 mismatched", p.stdout)
        self.assertIn(rs[3]["task_id"] + "#0: final_state_hash", p.stdout)

    def test_runs_record_their_physics_version_and_replay_with_it(self):
        header = read_json(os.path.join(self.full, "run.json"))
        self.assertEqual(header["config"]["physics_version"], 2)
        d = os.path.join(WORK, "replay-v2")
        shutil.copytree(self.full, d)
        p = run(["replay", d, "--picture-cache", os.path.join(WORK, "pictures")])
        self.assertIn("6 verified, 0 mismatched, 0 unverifiable (panda, physics v2) -> VERIFIED", p.stdout)
        self.assertEqual(read_json(os.path.join(d, "replay.json"))["physics_version"], 2)
        # The same log claiming version 1 does not verify: the version matters.
        header["config"]["physics_version"] = 1
        with open(os.path.join(d, "run.json"), "w") as f:
            json.dump(header, f)
        p = run(["replay", d, "--picture-cache", os.path.join(WORK, "pictures")], check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("0 verified, 6 mismatched", p.stdout)
        header["config"]["physics_version"] = 9
        with open(os.path.join(d, "run.json"), "w") as f:
            json.dump(header, f)
        p = run(["replay", d], check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("config.physics_version 9 is not supported; this wiser simulates versions "
                      "1..2", p.stderr)

    def test_a_log_made_with_physics_version_1_still_verifies(self):
        d = os.path.join(WORK, "physics-v1-run")
        shutil.copytree(os.path.join(FIXTURES, "physics-v1-run"), d)
        self.assertNotIn("physics_version", read_json(os.path.join(d, "run.json"))["config"])
        p = run(["replay", d, "--picture-cache", os.path.join(WORK, "pictures")])
        self.assertIn("4 episodes, 4 verified, 0 mismatched, 0 unverifiable (panda, physics v1) -> "
                      "VERIFIED", p.stdout)

    def test_resume_keeps_the_physics_version(self):
        p = run(["eval", "--policy", "expert", "--run-dir", self.full, "--physics-version", "1"] +
                common(WORK), check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("config.physics_version: 2 vs 1", p.stderr)
        # A folder from before physics versions were recorded is version 1.
        d = os.path.join(WORK, "old-v1")
        args = ["eval", "--policy", "expert", "--run-dir", d, "--physics-version", "1", "--split",
                "test", "--filter", "^test/animal/0$", "--frames=false", "--picture-cache",
                os.path.join(WORK, "pictures")]
        run(args)
        header = read_json(os.path.join(d, "run.json"))
        del header["config"]["physics_version"]
        with open(os.path.join(d, "run.json"), "w") as f:
            json.dump(header, f)
        p = run(args)
        self.assertIn("1 already in", p.stderr)
        self.assertIn("0 to run", p.stderr)

    def test_videos_and_frames_are_named_by_split_task_and_episode(self):
        d = os.path.join(WORK, "media")
        run(["eval", "--policy", "expert", "--run-dir", d, "--split", "test", "--filter",
             "^test/animal/4$", "--rounds", "2", "--videos", "--picture-cache",
             os.path.join(WORK, "pictures")])
        for ep in (0, 1):
            stem = "test_animal_04_ep%d" % ep
            with open(os.path.join(d, "videos", stem + ".mp4"), "rb") as f:
                head = f.read(12)
            self.assertEqual(head[4:8], b"ftyp", "not an MP4 file")
            for which in ("first", "last"):
                with open(os.path.join(d, "frames", "%s_%s.jpg" % (stem, which)), "rb") as f:
                    self.assertEqual(f.read(3), b"\xff\xd8\xff", "not a JPEG file")
        self.assertEqual(sorted(os.listdir(os.path.join(d, "videos"))),
                         ["test_animal_04_ep0.mp4", "test_animal_04_ep1.mp4"])

    def test_bad_shard_flag_is_a_usage_error(self):
        p = run(["eval", "--policy", "expert", "--run-dir", os.path.join(WORK, "x"), "--shard",
                 "3/3"] + common(WORK), check=False)
        self.assertEqual(p.returncode, 2)
        self.assertIn("shard '3/3': need 0 <= i < n", p.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
