"""wiser-mini in miniature: the knowledge table, the corpus, a tiny training run.

    PYTHONPATH=.:tests/python /usr/bin/python3 tests/mini/mini_test.py <wiser binary> <work folder>

(CTest sets PYTHONPATH: the repository root for the mini package, tests/python for
test_support's checks.) Checks:
  0. `wiser facts` writes the scene facts the knowledge table reads its shapes from; without
     them the knowledge table and the world model stop with a message naming the command;
  1. the corpus does not depend on the task catalog: `wiser corpus` run with
     the bundled catalog and with a changed one (WISER_CATALOG; every picture
     drawn differently) writes byte-identical folders, while `wiser render
     --category` shows that the changed catalog was in effect;
  2. the corpus is deterministic and resumable (a removed scene is re-made
     byte-identically);
  3. a tiny configuration trains (< 2 min), its loss falls, and the exported
     TorchScript module loads and embeds texts and clips into unit vectors of
     the documented shape, and reads a word it never saw (no word dropped);
     the contamination report runs on the test split; the knowledge second hop
     (mini/second_hop.py) is set in the weights and finds an entry from its own
     gloss;
  4. the grounded world model (mini/gwm.py) trains on a few training-split
     demonstrations on top of it, its loss falls, its manifest holds both
     digests, and `wiser eval --policy gwm-mpc --backend mini` runs an episode
     with it, recording the GWM's digest in run.json; with --action-encoder (GWM-MPC-AC) it
     trains on the joints instead, its export has encode_actions and no encode_clips, and an
     episode with it renders no clips and sits beside the paper's GWM ablation rows.
"""

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys

from test_support import PYTHON as PY, ROOT, Checks

check = Checks()


def digest_tree(folder):
    h = hashlib.sha256()
    for base, dirs, files in os.walk(folder):
        dirs.sort()
        for name in sorted(files):
            path = os.path.join(base, name)
            h.update(os.path.relpath(path, folder).encode() + b"\0")
            with open(path, "rb") as f:
                h.update(f.read())
    return h.hexdigest()


def attempt(cmd, env=None, timeout=600):
    """(exit code, or None on a timeout; stdout; stderr) of cmd, run from the repository root."""
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout, cwd=ROOT)
        return r.returncode, r.stdout, r.stderr
    except subprocess.TimeoutExpired as e:
        return None, e.stdout or "", e.stderr or ""


def run(cmd, env=None, timeout=600):
    """stdout of cmd, which must exit 0: a failure is a failed check and ends the test, since the
    later steps use what this one makes."""
    code, out, err = attempt(cmd, env, timeout)
    if not check(code == 0, f"{' '.join(os.path.basename(c) for c in cmd[:3])} exits 0",
                 f"{' '.join(cmd)} exited {code}\n{out[-3000:]}\n{err[-3000:]}"):
        check.finish()
    return out


def main():
    wiser, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    knowledge = os.path.join(work, "knowledge.json")
    facts = os.path.join(work, "scene_facts.json")
    missing = os.path.join(work, "no", "scene_facts.json")
    code, _, err = attempt([PY, "-m", "mini.knowledge", "--facts", missing, "--out", knowledge])
    check(code == 1 and f"`wiser facts --out {missing}` writes it" in err,
          "knowledge without scene facts: exit 1 naming `wiser facts`", f"exit {code}: {err[-500:]}")
    run([wiser, "facts", "--out", facts, "--cards-dir", os.path.join(work, "cards")])
    run([PY, "-m", "mini.knowledge", "--facts", facts, "--out", knowledge])
    shapes = sorted(p["name"] for p in json.load(open(knowledge))["pictures"]
                    if p["id"].startswith("shape-"))
    check(shapes == json.load(open(facts))["picture_shapes"] and len(shapes) == 16,
          "the knowledge table's shapes are the scene facts' 16", str(shapes))

    # 1. Catalog independence.
    with open(os.path.join(ROOT, "tasks", "catalog.json")) as f:
        catalog = json.load(f)
    changed = json.loads(json.dumps(catalog))
    number = 100
    for cat in changed["categories"]:
        for split in ("train", "test"):
            scene = cat[split]
            for p in scene["pictures"]:
                p["source"] = {"text": str(number)}  # every picture drawn differently
                number += 1
    changed_path = os.path.join(work, "changed_catalog.json")
    with open(changed_path, "w") as f:
        json.dump(changed, f)
    outputs = {}
    for name, path in (("bundled", os.path.join(ROOT, "tasks", "catalog.json")),
                       ("changed", changed_path)):
        env = dict(os.environ, WISER_CATALOG=path)
        out = os.path.join(work, f"corpus-{name}")
        run([wiser, "corpus", "--knowledge", knowledge, "--out", out, "--scenes", "6",
             "--frames", "4", "--seed", "3"], env=env)
        outputs[name] = digest_tree(out)
        run([wiser, "render", "--category", "animal", "--split", "test", "--out",
                      os.path.join(work, f"render-{name}"),
                      "--picture-cache", os.path.join(work, f"render-pictures-{name}")], env=env)
        outputs[name + "-render"] = hashlib.sha256(
            open(os.path.join(work, f"render-{name}", "main.png"), "rb").read()).hexdigest()
    check(outputs["bundled-render"] != outputs["changed-render"],
          "the changed catalog reaches `wiser render` (WISER_CATALOG)")
    check(outputs["bundled"] == outputs["changed"],
          f"the corpus is identical under a changed catalog ({outputs['bundled'][:16]})",
          f"{outputs['bundled']} != {outputs['changed']}")
    check(open(os.path.join(work, "corpus-bundled", "scene_facts.json")).read() == open(facts).read(),
          "the corpus folder holds the scene facts, equal to `wiser facts`'")

    # 2. Resume re-makes a removed scene byte-identically.
    corpus = os.path.join(work, "corpus-bundled")
    os.remove(os.path.join(corpus, "scenes", "000002.rgb"))
    run([wiser, "corpus", "--knowledge", knowledge, "--out", corpus, "--scenes", "6",
         "--frames", "4", "--seed", "3"])
    check(digest_tree(corpus) == outputs["bundled"], "resume re-makes the removed scene identically")

    # 3. A tiny training run.
    weights = os.path.join(work, "weights")
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    tiny = ["--corpus", corpus, "--knowledge", knowledge, "--steps", "100", "--batch", "32",
            "--locator-batch", "8", "--val-scenes", "1", "--eval-every", "100", "--locator-width", "8",
            "--colour-width", "8", "--picture-width", "8", "--text-width", "32", "--text-layers", "1",
            "--max-pieces", "3000"]
    for out in (weights, weights + "-again"):
        run([PY, "-m", "mini.train", "--out", out] + tiny, env=env, timeout=300)
    states = [json.load(open(os.path.join(out, "manifest.json")))["state_sha256"]
              for out in (weights, weights + "-again")]
    check(states[0] == states[1], f"deterministic from the seed (weights {states[0][:16]} twice)",
          str(states))
    log = [json.loads(line) for line in open(os.path.join(weights, "train_log.jsonl"))]
    totals = [e["total"] for e in log if "total" in e]
    check(len(totals) >= 2 and totals[-1] < totals[0], "the training loss falls", str(totals))
    manifest = json.load(open(os.path.join(weights, "manifest.json")))
    check(all(key in manifest for key in ("weights_sha256", "seed", "revision", "knowledge_sources",
                                          "wall_time_s", "final_losses", "command")),
          "the manifest holds the digests, seed, revision, sources, times, losses and command",
          str(sorted(manifest)))
    # One revision format in the binary and the manifests (12 hex digits, "-dirty" when a tracked
    # file differs from the commit); equal values only if nothing was committed since the build.
    version = re.search(r"\(git (\S+)\)", run([wiser, "version"]))
    stamp = re.compile(r"[0-9a-f]{12}(-dirty)?|unknown")
    check(version is not None and stamp.fullmatch(version.group(1))
          and stamp.fullmatch(manifest["revision"]),
          "the manifest's revision has the format `wiser version` prints",
          f"{manifest['revision']} vs {version.group(1) if version else None}")
    check(manifest["command"].startswith("/usr/bin/python3 -m mini.train --out "),
          "the manifest's command runs the module", manifest["command"])
    check(os.path.getsize(os.path.join(weights, "loss.png")) > 1000, "loss.png is drawn")
    embed = (
        "import torch,sys\n"
        "m=torch.jit.load(sys.argv[1])\n"
        "t=m.encode_text(['Pick up the red cube from the table','a picture of a dog'])\n"
        "u=m.encode_text(['Pick up the qzxv cube from the table'])\n"
        "assert not torch.allclose(u, m.encode_text(['Pick up the cube from the table'])), 'a word was dropped'\n"
        "c=m.encode_clips(torch.zeros(3,6,224,448,3,dtype=torch.uint8))\n"
        "assert t.shape==(2,196) and c.shape==(3,196), (t.shape,c.shape)\n"
        "assert torch.allclose(t.norm(dim=1),torch.ones(2),atol=1e-4)\n"
        "assert torch.allclose(c.norm(dim=1),torch.ones(3),atol=1e-4)\n"
        "print('ok')\n")
    code, _, err = attempt([PY, "-c", embed, os.path.join(weights, "wiser-mini.pt")], env=env)
    check(code == 0, "the exported module embeds texts and clips into unit vectors, no word dropped",
          err[-1500:])

    # The knowledge second hop: chosen on the training split, set in the weights in place.
    run([PY, "-m", "mini.second_hop", "--weights", os.path.join(weights, "wiser-mini.pt"),
         "--knowledge", knowledge, "--wiser", wiser], env=env, timeout=300)
    hop = json.load(open(os.path.join(weights, "manifest.json")))["second_hop"]
    check(hop["entries"] > 1000 and len(hop["grid"]) > 1 and 0.0 <= hop["alpha"] <= 1.0,
          "second hop: entries, grid and alpha recorded", json.dumps(hop)[:500])
    check(any(r["alpha"] == 1.0 for r in hop["grid"]), "second hop: the grid has the text tower alone")
    check(json.load(open(os.path.join(weights, "manifest.json")))["weights_sha256"] == hashlib.sha256(
        open(os.path.join(weights, "wiser-mini.pt"), "rb").read()).hexdigest(),
        "second hop: the manifest names the rewritten weights' digest")
    check_hop = (
        "import json,sys,torch\n"
        "m=torch.jit.load(sys.argv[1])\n"
        "m.hop_alpha=0.0\n"
        "m.hop_gamma=0.0\n"
        "m.hop_recognised=2.0\n"
        "k=json.load(open(sys.argv[2]))['pictures']\n"
        "found=0\n"
        "tried=[i for i,p in enumerate(k) if max(len(t) for t in p['texts'])>60][::40]\n"
        "for i in tried:\n"
        "    gloss=max(k[i]['texts'],key=len)\n"
        "    part=m.text_parts(['Place the grasped object to the '+gloss+' on the table'])[1][0]\n"
        "    best=int((m.hop_names@part).argmax())\n"
        "    found+=int(best==i or gloss in k[best]['texts'])\n"
        "assert found>=0.8*len(tried),(found,len(tried))\n"
        "assert torch.allclose(m.encode_text(['qzxv']),m.encode_text(['qzxv'])), 'nondeterministic'\n"
        "print(found,len(tried))\n")
    code, out, err = attempt([PY, "-c", check_hop, os.path.join(weights, "wiser-mini.pt"), knowledge],
                             env=env)
    found = out.split() if code == 0 else ["?", "?"]
    check(code == 0, f"second hop set (alpha {hop['alpha']}, beta {hop['beta']}); an entry's own "
          f"longest gloss finds it {found[0]} of {found[-1]} times", err[-1500:])

    # The contamination report on the committed corpus configuration (a smaller sample).
    report = os.path.join(work, "contamination.json")
    out = run([PY, "-m", "mini.contamination", "--knowledge", knowledge,
               "--samples", "3000", "--out", report], timeout=300)
    rows = json.load(open(report))["phrases"]
    kinds = {r["kind"] for r in rows}
    check(kinds == {"cube_colour", "cube_position", "picture_literal", "picture_knowledge"},
          f"contamination report on {len(rows)} test phrases of the four kinds", str(kinds))
    check(all(r["distance"] >= 0 and isinstance(r["unknown_words"], list) for r in rows),
          "contamination: every row has a distance and its unknown words")
    check("cube_position" in out, "contamination: the summary is printed", out[-500:])

    # 4. The world model on a few demonstrations.
    demos = os.path.join(work, "demos")
    run([wiser, "demos", "--out", demos, "--split", "train", "--categories", "animal",
         "--filter", "animal/(0|7)$", "--jobs", "2",
         "--picture-cache", os.path.join(work, "pictures")], timeout=300)
    gwm_out = os.path.join(work, "gwm")
    gwm = [PY, "-m", "mini.gwm", "--mini", os.path.join(weights, "wiser-mini.pt"), "--out", gwm_out,
           "--steps", "50", "--batch", "16", "--val-categories", "0"]
    bare = os.path.join(work, "demos-without-facts")
    os.makedirs(bare)
    for name in os.listdir(demos):
        if name.endswith(".h5"):
            os.link(os.path.join(demos, name), os.path.join(bare, name))
    code, _, err = attempt(gwm + ["--demos", bare], env=env, timeout=300)
    check(code != 0 and "scene_facts.json: no scene facts" in err and "`wiser demos" in err,
          "gwm on demonstrations without scene facts: stops naming `wiser demos`", err[-600:])
    run(gwm + ["--demos", demos], env=env, timeout=300)
    log = [json.loads(line) for line in open(os.path.join(gwm_out, "train_log.jsonl"))]
    totals = [e["total"] for e in log if "total" in e]
    check(len(totals) >= 2 and totals[-1] < totals[0], "the GWM loss falls", str(totals))
    manifest = json.load(open(os.path.join(gwm_out, "manifest.json")))
    check(bool(manifest["mini_weights_sha256"] and manifest["demos_sha256"]),
          "the GWM manifest holds both digests", json.dumps(manifest)[:500])
    run_dir = os.path.join(work, "gwm-run")
    run([wiser, "eval", "--policy", "gwm-mpc", "--backend", "mini", "--backend-weights",
         os.path.join(gwm_out, "wiser-gwm.pt"), "--split", "test", "--filter", "animal/4$",
         "--run-dir", run_dir, "--frames=false", "--picture-cache", os.path.join(work, "pictures")],
        env=env, timeout=300)
    header = json.load(open(os.path.join(run_dir, "run.json")))
    backend = header["context"]["policy"]["parameters"]["backend"]
    check(backend["backend"] == "mini" and backend["privileged"] is False
          and backend["weights_sha256"].endswith(manifest["weights_sha256"])
          and header["context"]["policy"]["parameters"]["compares_with"] == "GWM-MPC",
          "gwm-mpc ran an episode with the world model; run.json names its digest", str(backend))

    # GWM-MPC-AC: the learned action encoder on the same demonstrations.
    ac_out = os.path.join(work, "gwm-ac")
    run([PY, "-m", "mini.gwm", "--mini", os.path.join(weights, "wiser-mini.pt"), "--out", ac_out,
         "--steps", "50", "--batch", "16", "--locator-steps", "300", "--val-categories", "0",
         "--action-encoder", "--demos", demos], env=env, timeout=300)
    log = [json.loads(line) for line in open(os.path.join(ac_out, "train_log.jsonl"))]
    px = [e["locator_px"] for e in log if e.get("stage") == "action_encoder" and "locator_px" in e]
    check(len(px) >= 2 and px[-1] < 0.5 * px[0], "the action encoder's keyframe error falls", str(px))
    manifest = json.load(open(os.path.join(ac_out, "manifest.json")))
    check(manifest["compares_with"] == "GWM ablation" and "GWM-AC" in manifest["model"],
          "the GWM-AC manifest names its paper group", json.dumps(manifest)[:500])
    code, out, err = attempt([PY, "-c", "import sys,torch\nm=torch.jit.load(sys.argv[1])\n"
                              "print(m._c._has_method('encode_actions'), m._c._has_method('encode_clips'))",
                              os.path.join(ac_out, "wiser-gwm.pt")], env=env)
    check(code == 0 and out.split() == ["True", "False"], "the GWM-AC export has encode_actions, no encode_clips",
          out + err[-500:])
    run_dir = os.path.join(work, "gwm-ac-run")
    run([wiser, "eval", "--policy", "gwm-mpc", "--backend", "mini", "--backend-weights",
         os.path.join(ac_out, "wiser-gwm.pt"), "--split", "test", "--filter", "animal/4$",
         "--run-dir", run_dir, "--frames=false", "--picture-cache", os.path.join(work, "pictures")],
        env=env, timeout=300)
    parameters = json.load(open(os.path.join(run_dir, "run.json")))["context"]["policy"]["parameters"]
    episodes = [json.loads(line) for line in open(os.path.join(run_dir, "episodes.jsonl"))]
    queries = episodes[0]["queries"] if len(episodes) == 1 else []
    check(len(episodes) == 1 and episodes[0]["outcome"] in ("success", "failure") and len(queries) > 0
          and all("actions_ms" in q["timing"]["backend"] for q in queries),
          "gwm-mpc with the GWM-AC planned an episode without an error, every replan through "
          "encode_actions", json.dumps(episodes)[:800])
    check(parameters["clips_rendered"] is False and parameters["compares_with"] == "GWM ablation"
          and parameters["backend"]["action_input"] == "keyframe joints and gripper"
          and parameters["backend"]["weights_sha256"].endswith(manifest["weights_sha256"]),
          "gwm-mpc with the GWM-AC renders no clips and sits beside the GWM ablation rows",
          json.dumps(parameters)[:800])
    check.finish()


if __name__ == "__main__":
    main()
