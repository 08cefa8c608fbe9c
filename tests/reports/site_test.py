"""The reports commands end to end, and the HTML site rendered in headless Chromium.

Builds synthetic run folders (three standard-protocol runs, one complete subset run, an
incomplete run, one of an unknown schema version (3), one on another catalog version, a folder that is no
run) plus a small real expert run (`wiser eval`, two test tasks with frames and videos), then:
  - `wiser leaderboard DIR --out SITE`: replays the real run, ranks the standard runs;
  - Chromium --dump-dom of every page reachable from index.html: the leaderboard has one row
    per ranked run, every href/src in the rendered DOM names an existing file (nothing from
    the network), no script error is logged;
  - screenshots of the index and a run page (WORK/screenshots/*.png);
  - `wiser web` twice on the same runs gives byte-identical sites;
  - `wiser report` formats, and its usage and input errors.
Installs nothing: Chromium comes from scripts/install-deps.sh.

usage: site_test.py WISER WORK_DIR
"""
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
import urllib.parse

WISER = sys.argv[1]
WORK = os.path.abspath(sys.argv[2])
CHROMIUM = "/usr/bin/chromium"
RUNS = os.path.join(WORK, "runs")
SITE = os.path.join(WORK, "site")
SHOTS = os.path.join(WORK, "screenshots")
CATEGORIES = [
    "country", "number", "animal", "logo", "fruit", "vegetable", "food", "electronics",
    "instruments", "furniture", "sports", "vehicles", "clothing", "tools", "landscape", "shapes",
    "traffic_sign", "animal_extra", "kitchenware", "weather", "num_extra", "building", "office",
    "food_extra"]
MODES = ["success", "wrong_cube", "wrong_picture", "dropped", "timed_out", "error"]


def run(args, check=True, timeout=600):
    p = subprocess.run([WISER] + args, capture_output=True, text=True, timeout=timeout)
    if check and p.returncode != 0:
        raise AssertionError("wiser %s failed (%d):\n%s\n%s" % (" ".join(args), p.returncode,
                                                               p.stdout, p.stderr))
    return p


def record(split, category, index, mode, plan_index):
    """An episode record whose metrics give failure mode `mode`."""
    cube, picture = index // 3, index % 3
    success = mode == "success"
    moved = [0.0001] * 4
    metrics = {"grasp": success, "reach": success, "success": success, "success_once": success,
               "first_grasp_step": -1, "held_cube_end": -1, "cube_nearest_picture": 0,
               "tcp_nearest_picture": picture, "cube_to_goal_m": 0.2, "tcp_to_goal_m": 0.2,
               "cubes_moved_m": moved, "steps": 120,
               "step_flags": {"grasp": "", "reach": "", "success": ""}}
    if success:
        metrics.update(first_grasp_step=46, held_cube_end=cube, cube_nearest_picture=picture,
                       cube_to_goal_m=0.004, tcp_to_goal_m=0.01)
        moved[cube] = 0.2
    elif mode == "wrong_cube":
        metrics.update(first_grasp_step=40, held_cube_end=(cube + 1) % 4)
        moved[(cube + 1) % 4] = 0.1
    elif mode == "wrong_picture":
        metrics.update(first_grasp_step=40, held_cube_end=cube,
                       cube_nearest_picture=(picture + 1) % 3)
        moved[cube] = 0.25
    elif mode == "dropped":
        metrics.update(first_grasp_step=40)
    r = {"task_id": "%s/%s/%d" % (split, category, index), "split": split,
         "category": category, "index": index, "episode": 0, "plan_index": plan_index,
         "seed": plan_index, "instruction": "Pick up cube %d and place it onto picture %d."
         % (cube, picture), "cube_by_colour": index % 2 == 0,
         "picture_literal": (index // 2) % 2 == 0,
         "outcome": "success" if success else ("error" if mode == "error" else "failure"),
         "reason": "step_timeout" if mode == "error" else "", "detail": "",
         "replan_steps": 20, "start_joints": [0] * 9, "actions": [], "metrics": metrics,
         "final_state_hash": "00", "queries": [{"step": 0, "rows": 20, "latency_ms": 12.5}],
         "timing": {"wall_s": 1.5, "policy_s": 0.1, "render_s": 0.4, "physics_s": 0.9,
                    "env_steps_per_s": 80.0}}
    return r


def header(label, planned=576, privileged=False, split="both", catalog="wiser-catalog-1",
           schema=1):
    parameters = {"privileged": True} if privileged else {"backend": "jax"}
    return {"schema_version": schema,
            "config": {"policy": "expert" if privileged else "socket", "label": label,
                       "catalog_version": catalog,
                       "selection": {"split": split, "categories": "", "filter": ""},
                       "rounds": 1, "seed": 0, "replan_steps_flag": 0, "episode_steps": 120,
                       "cameras": {"main": [448, 224], "wrist": [128, 128]}, "shard": "0/1"},
            "operational": {"jobs": 1},
            "context": {"git_revision": "synthetic", "date": "2025-01-02T03:04:05Z",
                        "planned_episodes": planned, "replan_steps": 20,
                        "policy": {"name": "expert" if privileged else "socket",
                                   "protocol": "builtin" if privileged else "openpi-websocket/1",
                                   "endpoint": "", "metadata": {"model": label + "-model"},
                                   "parameters": parameters}}}


def write_run(name, head, records, revision=None):
    d = os.path.join(RUNS, name)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "run.json"), "w") as f:
        json.dump(head, f, indent=2)
    with open(os.path.join(d, "episodes.jsonl"), "w") as f:
        for r in records:
            f.write(json.dumps(r, sort_keys=True) + "\n")
    if revision:
        with open(os.path.join(d, "replay.json"), "w") as f:
            json.dump({"schema_version": 1, "verdict": "verified", "episodes": len(records),
                       "verified": len(records), "unverifiable": 0, "mismatches": [],
                       "problems": [], "context": {"git_revision": revision}}, f)
    return d


def standard(mode_of):
    out, plan = [], 0
    for split in ("train", "test"):
        for c, category in enumerate(CATEGORIES):
            for i in range(12):
                out.append(record(split, category, i, mode_of(split, c, i), plan))
                plan += 1
    return out


class LinkCollector(html.parser.HTMLParser):
    """href/src values, element ids, and the rows of the ranked leaderboard table."""

    def __init__(self):
        super().__init__()
        self.links, self.ids, self.ranked_rows = [], set(), 0
        self.in_leaderboard = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "table" and a.get("id") == "leaderboard":
            self.in_leaderboard = True
        if tag == "tr" and self.in_leaderboard and "ranked-run" in a.get("class", "").split():
            self.ranked_rows += 1
        for key in ("href", "src"):
            if a.get(key) is not None:
                self.links.append(a[key])

    def handle_endtag(self, tag):
        if tag == "table":
            self.in_leaderboard = False


def chromium(args):
    profile = tempfile.mkdtemp(prefix="wiser-chromium-")
    try:
        cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
               "--no-first-run", "--disable-background-networking", "--disable-component-update",
               "--disable-sync", "--hide-scrollbars", "--user-data-dir=" + profile,
               "--enable-logging=stderr", "--v=0"] + args
        return subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def url(path):
    return "file://" + urllib.parse.quote(os.path.abspath(path))


def dump_dom(path):
    p = chromium(["--dump-dom", url(path)])
    if p.returncode != 0 or "<html" not in p.stdout:
        raise AssertionError("chromium could not render %s (%d):\n%s" % (path, p.returncode,
                                                                         p.stderr[-3000:]))
    return p.stdout, p.stderr


def tree_bytes(root):
    out = {}
    for dirpath, _, files in os.walk(root):
        for f in files:
            p = os.path.join(dirpath, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, root)] = fh.read()
    return out


class SiteTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not os.access(CHROMIUM, os.X_OK):
            raise AssertionError("%s not found: run scripts/install-deps.sh (package chromium)"
                                 % CHROMIUM)
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(RUNS)
        m = re.search(r"\(git (\S+)\)", run(["version"]).stdout)
        cls.revision = m.group(1)
        rev = cls.revision
        cls.expert = write_run("expert", header("expert", privileged=True),
                               standard(lambda s, c, i: "success"), rev)
        # Fake media for two episodes: links must appear for exactly these.
        os.makedirs(os.path.join(cls.expert, "frames"))
        for stem in ("test_animal_04_ep0", "train_country_00_ep0"):
            for end in ("_first.jpg", "_last.jpg"):
                with open(os.path.join(cls.expert, "frames", stem + end), "wb") as f:
                    f.write(b"\xff\xd8\xff\xd9")
        write_run("vla-a", header("vla-a"), standard(
            lambda s, c, i: "success" if (s == "train" and (c + i) % 7) or (c + i) % 3 == 0
            else MODES[1 + (c + i) % 5]), rev)
        write_run("vla-b", header("vla-b"), standard(
            lambda s, c, i: "success" if (s == "train" and i < 11) or (s == "test" and i < 2)
            else MODES[1 + (c * 12 + i) % 4]), rev)
        subset = [record("test", "animal", i, "success" if i < 6 else "wrong_picture", i)
                  for i in range(12)]
        write_run("subset", header("subset", planned=12, split="test"), subset, rev)
        write_run("partial", header("partial"), standard(lambda s, c, i: "success")[:100])
        write_run("schema-v3", header("schema-v3", schema=3), [])
        write_run("old-catalog", header("old-catalog", catalog="wiser-catalog-0"),
                  standard(lambda s, c, i: "success"), rev)
        os.makedirs(os.path.join(RUNS, "notes"))  # no run.json: skipped
        # A real run: two test tasks with frames and videos; replayed by the leaderboard.
        cls.real = os.path.join(RUNS, "expert-real")
        run(["eval", "--policy", "expert", "--split", "test", "--filter",
             "^test/animal/(0|4)$", "--label", "expert-real", "--run-dir", cls.real, "--picture-cache",
             os.path.join(WORK, "pictures"), "--frames", "true", "--videos", "true"])
        # As evaluated, the run is live (this build, this host): not replayed.
        cls.live_board = run(["leaderboard", RUNS, "--replay", "auto", "--picture-cache",
                              os.path.join(WORK, "pictures")])
        # Delivered as logs from elsewhere: the leaderboard replays it.
        with open(os.path.join(cls.real, "run.json")) as f:
            real_header = json.load(f)
        real_header["context"]["host"] = "another-machine"
        with open(os.path.join(cls.real, "run.json"), "w") as f:
            json.dump(real_header, f, indent=2)
        cls.board = run(["leaderboard", RUNS, "--out", SITE, "--picture-cache",
                         os.path.join(WORK, "pictures")])

    def test_leaderboard_markdown_ranks_and_separates(self):
        md = self.board.stdout
        ranked = md[md.index("## Ranked"):md.index("## Not ranked")]
        rows = [l for l in ranked.splitlines() if re.match(r"\| \d+ \|", l)]
        self.assertEqual([r.split("|")[2].strip() for r in rows],
                         ["expert [privileged]", "vla-a", "vla-b"])
        unranked = md[md.index("## Not ranked"):md.index("## Not included")]
        self.assertIn("| subset |", unranked)
        self.assertIn("| expert-real [privileged] |", unranked)
        excluded = md[md.index("## Not included"):md.index("## Reference")]
        self.assertIn("incomplete: 100 of 576 planned episodes", excluded)
        self.assertIn("schema_version 3 is not supported", excluded)
        self.assertIn("other catalog: the run used catalog version 'wiser-catalog-0'", excluded)
        self.assertIn("ManiSkill", md[md.index("## Reference"):])
        self.assertIn("skipping '%s' (no run.json)" % os.path.join(RUNS, "notes"),
                      self.board.stderr)

    def test_a_live_run_of_this_build_is_not_replayed(self):
        self.assertNotIn("replaying '%s'" % self.real, self.live_board.stderr)
        self.assertIn("evaluated live by this build", self.live_board.stdout)

    def test_leaderboard_replayed_the_real_run(self):
        with open(os.path.join(self.real, "replay.json")) as f:
            replay = json.load(f)
        self.assertEqual(replay["verdict"], "verified")
        self.assertEqual(replay["context"]["git_revision"], self.revision)
        self.assertIn("replaying '%s'" % self.real, self.board.stderr)
        # Synthetic runs carry a verdict from this build: not replayed again.
        self.assertNotIn("replaying '%s'" % os.path.join(RUNS, "vla-a"), self.board.stderr)

    def test_pages_render_and_every_link_resolves(self):
        pages, seen = [os.path.join(SITE, "index.html")], set()
        ranked_rows = None
        while pages:
            page = os.path.realpath(pages.pop())
            if page in seen:
                continue
            seen.add(page)
            dom, log = dump_dom(page)
            self.assertNotIn("Uncaught", log, page)
            links = LinkCollector()
            links.feed(dom)
            if page.endswith(os.path.join(SITE, "index.html")):
                ranked_rows = links.ranked_rows
            for link in links.links:
                parsed = urllib.parse.urlparse(link)
                self.assertEqual(parsed.scheme, "", "%s links elsewhere: %s" % (page, link))
                if not parsed.path:  # an anchor on the same page
                    self.assertIn(parsed.fragment, links.ids, "%s: #%s" % (page, link))
                    continue
                target = os.path.normpath(os.path.join(os.path.dirname(page),
                                                       urllib.parse.unquote(parsed.path)))
                self.assertTrue(os.path.isfile(target), "%s: %s -> %s" % (page, link, target))
                if target.endswith(".html"):
                    pages.append(target)
        self.assertEqual(ranked_rows, 3)
        run_pages = sorted(os.path.relpath(p, SITE) for p in seen if "/runs/" in p)
        self.assertEqual(run_pages, sorted("runs/%s/index.html" % n for n in (
            "expert", "vla-a", "vla-b", "subset", "expert-real", "partial", "old-catalog")))
        self.assertIn(os.path.realpath(os.path.join(SITE, "protocol.html")), seen)

    def test_media_are_copied_and_linked(self):
        page = open(os.path.join(SITE, "runs", "expert", "index.html")).read()
        self.assertIn('href="frames/test_animal_04_ep0_first.jpg"', page)
        self.assertNotIn("test_animal_05_ep0", page)
        self.assertTrue(os.path.isfile(os.path.join(SITE, "runs", "expert", "frames",
                                                    "train_country_00_ep0_last.jpg")))
        real = open(os.path.join(SITE, "runs", "expert-real", "index.html")).read()
        for link in ("frames/test_animal_04_ep0_first.jpg", "frames/test_animal_04_ep0_last.jpg",
                     "videos/test_animal_04_ep0.mp4", "videos/test_animal_00_ep0.mp4"):
            self.assertIn('href="%s"' % link, real)
        self.assertIn("privileged", real)

    def test_screenshots(self):
        os.makedirs(SHOTS, exist_ok=True)
        for name, page in (("index", os.path.join(SITE, "index.html")),
                           ("run_vla-a", os.path.join(SITE, "runs", "vla-a", "index.html"))):
            png = os.path.join(SHOTS, name + ".png")
            p = chromium(["--screenshot=" + png, "--window-size=1280,2000", url(page)])
            self.assertEqual(p.returncode, 0, p.stderr[-3000:])
            with open(png, "rb") as f:
                data = f.read()
            self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
            self.assertGreater(len(data), 20000)  # a page, not a blank
            print("screenshot:", png)

    def test_web_is_byte_identical(self):
        dirs = [os.path.join(RUNS, n) for n in ("vla-a", "expert", "subset")]
        a, b = os.path.join(WORK, "web_a"), os.path.join(WORK, "web_b")
        out = run(["web"] + dirs + ["--out", a]).stdout
        self.assertIn("(2 ranked, 1 unranked, 0 not included)", out)
        run(["web"] + dirs + ["--out", b])
        ta, tb = tree_bytes(a), tree_bytes(b)
        self.assertEqual(sorted(ta), sorted(tb))
        for name in ta:
            self.assertEqual(ta[name], tb[name], name)

    def test_report_formats(self):
        vla, expert = os.path.join(RUNS, "vla-a"), self.expert
        md = run(["report", vla, expert]).stdout
        self.assertIn("| Run | Policy | Train n | Train Grasp |", md)
        self.assertIn("| expert [privileged] |", md)
        self.assertIn("### Failure modes", md)
        out = os.path.join(WORK, "report")
        for fmt, files in (("csv", ["runs.csv", "rates.csv", "failure_modes.csv",
                                    "episodes.csv"]),
                           ("json", ["report.json"]), ("tex", ["table.tex", "categories.tex"]),
                           ("markdown", ["report.md"])):
            run(["report", vla, expert, "--format", fmt, "--out", out])
            for f in files:
                self.assertTrue(os.path.isfile(os.path.join(out, f)), f)
        with open(os.path.join(out, "report.json")) as f:
            self.assertEqual(json.load(f)["schema_version"], 1)
        tex = open(os.path.join(out, "table.tex")).read()
        self.assertIn("\\textbf{1.00}", tex)
        self.assertIn("\\underline{", tex)

    def test_report_errors(self):
        p = run(["report", "--bogus", "1"], check=False)
        self.assertEqual(p.returncode, 2)
        self.assertIn("unknown flag '--bogus'", p.stderr)
        p = run(["report", self.expert, "--format", "csv"], check=False)
        self.assertEqual(p.returncode, 2)
        self.assertIn("--format csv writes files: give --out DIR", p.stderr)
        p = run(["report"], check=False)
        self.assertEqual(p.returncode, 2)
        p = run(["report", os.path.join(RUNS, "schema-v3")], check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("run.json schema_version 3 is not supported; this wiser reads versions 1 to 2",
                      p.stderr)
        p = run(["report", os.path.join(RUNS, "notes")], check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("no run.json", p.stderr)
        p = run(["report", os.path.join(RUNS, "partial")])  # shown, with a note
        self.assertIn("incomplete: 100 of 576 planned episodes", p.stderr)
        p = run(["web", self.expert], check=False)
        self.assertEqual(p.returncode, 2)
        self.assertIn("--out DIR is required", p.stderr)
        p = run(["leaderboard", os.path.join(WORK, "nothing-here")], check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("is not a folder", p.stderr)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
