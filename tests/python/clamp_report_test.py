#!/usr/bin/python3
"""What a user reads about a socket policy's run, through the wiser binary:

  1. out-of-range actions are clamped and counted per episode (rows, which entries) in
     episodes.jsonl, warned about once per run on stderr naming the joints and their valid ranges,
     and shown in the end-of-run summary, `wiser report` (Markdown, CSV, JSON) and the run page
  2. the run is labelled by the metadata's `policy`; a resume without --label keeps it; an explicit
     --label wins; the site's Policy cell leads with that name and a short digest (the whole
     provenance in its tooltip)
  3. `wiser report --format csv|json --out DIR` prints nothing to stdout and names the files
  4. episodes.csv has the instruction, CSV-quoted
  5. the site's "Departs from the protocol" cell holds short tags; the legend says each once

usage: clamp_report_test.py WISER_BINARY WORK_DIR
"""
import csv
import json
import os
import re
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_support  # noqa: E402
from test_support import HERE, PYTHON, Background, Checks, read_episodes, tail  # noqa: E402

RUN_S = 300
DIGEST = "sha256:" + "0123456789abcdef" * 4
JOINT1_UPPER = 2.8973  # panda_joint1's URDF limit (scenes/robots/panda/panda.urdf)

wiser, work, cache = test_support.fresh_work(sys.argv)
check = Checks()


def run_out(cmd, timeout_s=RUN_S):
    return test_support.run_out(cmd, timeout_s)

read = test_support.read_text


def eval_cmd(port, run_dir, *flags, tasks=r"^test/animal/[01]$"):
    return [wiser, "eval", "--policy", f"ws://127.0.0.1:{port}", "--split", "test", "--filter",
            tasks, "--picture-cache", cache, "--frames=false", "--run-dir", run_dir, *flags]


server = Background([PYTHON, "-B", os.path.join(HERE, "stateful_server.py"), "--port", "0",
                     "--out-of-range", "--metadata",
                     json.dumps({"policy": "far-out-vla", "checkpoint": DIGEST})], "server")
port = server.port()
if not check(port is not None, "the out-of-range server listens", server.stderr()):
    check.finish()

# ---- 1: clamping is counted and warned about once --------------------------------------------------
run_dir = os.path.join(work, "far")
code, out, err = run_out(eval_cmd(port, run_dir))
check(code == 0, "1: the run exits 0 (clamping is not an error)", f"exit {code}; {tail(err)}")
records = read_episodes(run_dir)
check(len(records) == 2, "1: two episodes are recorded", repr(len(records)))
for r in records:
    # Counted from the recorded (unclamped) actions: the same numbers the record must hold.
    rows = sum(1 for a in r["actions"] if a[0] > JOINT1_UPPER or abs(a[7]) > 1)
    joint1 = sum(1 for a in r["actions"] if a[0] > JOINT1_UPPER)
    gripper = sum(1 for a in r["actions"] if abs(a[7]) > 1)
    steps = len(r["actions"])
    check(r.get("clamped") == {"rows": rows, "entries": [joint1, 0, 0, 0, 0, 0, 0, gripper]} and
          rows == 3 * steps // 20 and gripper == steps // 20,
          f"1: {r['task_id']}: the record counts the clamped rows and entries",
          f"{r.get('clamped')} vs rows {rows}, joint 1 {joint1}, gripper {gripper} of {steps}")
warnings = [line for line in err.splitlines() if "out of range and clamped" in line]
check(len(warnings) == 1, "1: one warning per run on stderr", tail(err))
check(warnings and "joint 1 (panda_joint1, valid [-2.8973, 2.8973] rad)" in warnings[0] and
      "gripper (valid [-1, 1])" in warnings[0] and "joint 2" not in warnings[0],
      "1: the warning names the clamped joints and their valid ranges", tail(err))
total_rows = sum(r.get("clamped", {}).get("rows", 0) for r in records)
total_grip = sum(r.get("clamped", {}).get("entries", [0] * 8)[7] for r in records)
summary = (f"clamped: 2 episodes, {total_rows} action rows (joint 1 in {total_rows}, gripper in "
           f"{total_grip})")
check(summary in out, "1: the end-of-run summary says what was clamped", tail(out))

# ---- 2: the label is the metadata's policy -----------------------------------------------------------
header = json.loads(read(os.path.join(run_dir, "run.json")))
check(header["config"]["label"] == "far-out-vla", "2: the run is labelled by the metadata's policy",
      repr(header["config"].get("label")))
check("wiser eval  far-out-vla  (" in out, "2: the summary's title names it", tail(out))
code, out, err = run_out(eval_cmd(port, run_dir))
check(code == 0 and "0 to run" in err and "wiser eval  far-out-vla  (" in out,
      "2: a resume without --label matches the folder and keeps its label",
      f"exit {code}; {tail(err)}")
labelled = os.path.join(work, "labelled")
code, out, err = run_out(eval_cmd(port, labelled, "--label", "mine", tasks=r"^test/animal/0$"))
check(code == 0 and json.loads(read(os.path.join(labelled, "run.json")))["config"]["label"] ==
      "mine", "2: an explicit --label wins", f"exit {code}; {tail(err)}")
server.stop()

# ---- 1, 3, 4: the report ------------------------------------------------------------------------------
code, out, err = run_out([wiser, "report", run_dir])
check(code == 0 and f"- Clamped actions: 2 episodes, {total_rows} action rows" in out,
      "1: the Markdown report shows the clamped rows", f"exit {code}; {tail(out)} {tail(err)}")
csv_dir = os.path.join(work, "csv")
code, out, err = run_out([wiser, "report", run_dir, "--format", "csv", "--out", csv_dir])
check(code == 0 and out == "", "3: --format csv --out prints nothing to stdout", tail(out))
check("wrote episodes.csv, failure_modes.csv, rates.csv, runs.csv to " + csv_dir in err,
      "3: stderr names the files written", tail(err))
with open(os.path.join(csv_dir, "episodes.csv"), newline="") as f:
    rows = list(csv.DictReader(f))
by_task = {r["task_id"]: r for r in records}
check(len(rows) == 2 and all(row["instruction"] == by_task[row["task_id"]]["instruction"] and
                             row["clamped_rows"] == str(by_task[row["task_id"]]["clamped"]["rows"])
                             for row in rows),
      "4: episodes.csv has each episode's instruction and clamped rows",
      repr([(row.get("instruction"), row.get("clamped_rows")) for row in rows]))
with open(os.path.join(csv_dir, "runs.csv"), newline="") as f:
    run_rows = list(csv.DictReader(f))
check(run_rows and run_rows[0]["clamped_rows"] == str(total_rows) and
      run_rows[0]["clamped_episodes"] == "2", "1: runs.csv counts the clamped rows", repr(run_rows))
json_dir = os.path.join(work, "json")
code, out, err = run_out([wiser, "report", run_dir, "--format", "json", "--out", json_dir])
report = json.loads(read(os.path.join(json_dir, "report.json")))
clamped = report["runs"][0].get("clamped") if report.get("runs") else None
check(code == 0 and out == "" and clamped == {"episodes": 2, "rows": total_rows,
                                              "entries": [total_rows, 0, 0, 0, 0, 0, 0, total_grip]},
      "1, 3: report.json counts the clamped rows; nothing on stdout", f"{clamped}; {tail(out)}")

# ---- 1, 2, 5: the site ----------------------------------------------------------------------------------
site = os.path.join(work, "site")
code, out, err = run_out([wiser, "web", run_dir, labelled, "--out", site])
check(code == 0, "the site is written", f"exit {code}; {tail(err)}")
index = read(os.path.join(site, "index.html")) if code == 0 else ""
cells = re.findall(r'<td class="policy" title="([^"]*)">([^<]*)</td>', index)
check(len(cells) == 2 and all(short == "far-out-vla (checkpoint=sha256:01234567)" and
                              DIGEST in title for title, short in cells),
      "2: the Policy cell shows the metadata's policy and a short digest, the whole in the tooltip",
      repr(cells))
why = re.findall(r'<td class="why">(.*?)</td>', index)
check(len(why) == 2 and all('<span title="split &#39;test&#39; (standard: both)">split &#39;test&#39;'
                            '</span>' in w for w in why),
      "5: each deviation cell holds short tags with the whole text as a tooltip", repr(why))
legend = re.findall(r'<p class="legend">Departures: (.*?)</p>', index)
check(len(legend) == 1 and legend[0].count("split &#39;test&#39; in 2 runs (standard: both)") == 1 and
      legend[0].count("standard: 576") == 1 and "2 episodes in 1 run, 1 episodes in 1 run (" in legend[0],
      "5: the legend says each distinct deviation once, with its count, and each standard once",
      repr(legend))
page_path = os.path.join(site, "runs", "far", "index.html")
page = read(page_path) if os.path.exists(page_path) else ""
check(f"<dt>Clamped actions</dt><dd>2 episodes, {total_rows} action rows (joint 1 in {total_rows}, "
      f"gripper in {total_grip}) out of range" in page, "1: the run page shows the clamped rows",
      tail(page[page.find("<dl"):], 2000))

check.finish()
