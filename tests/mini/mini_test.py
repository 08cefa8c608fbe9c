"""wiser-mini in miniature: the knowledge table, the corpus, a tiny training run.

    /usr/bin/python3 tests/mini/mini_test.py <wiser binary> <work folder>

Checks:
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
     with it, recording the GWM's digest in run.json.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
PY = "/usr/bin/python3"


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


def run(cmd, env=None, timeout=600):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    if r.returncode != 0:
        raise SystemExit(f"FAIL: {' '.join(cmd)} exited {r.returncode}\n{r.stdout}\n{r.stderr}")
    return r


def main():
    wiser, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    knowledge = os.path.join(work, "knowledge.json")
    run([PY, os.path.join(ROOT, "mini", "knowledge.py"), "--out", knowledge])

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
        render = run([wiser, "render", "--category", "animal", "--split", "test", "--out",
                      os.path.join(work, f"render-{name}"),
                      "--picture-cache", os.path.join(work, f"render-pictures-{name}")], env=env)
        outputs[name + "-render"] = hashlib.sha256(
            open(os.path.join(work, f"render-{name}", "main.png"), "rb").read()).hexdigest()
    assert outputs["bundled-render"] != outputs["changed-render"], \
        "the changed catalog did not reach `wiser render` (WISER_CATALOG ignored?)"
    assert outputs["bundled"] == outputs["changed"], \
        f"the corpus changed with the catalog: {outputs['bundled']} != {outputs['changed']}"
    print(f"ok: corpus identical under a changed catalog ({outputs['bundled'][:16]}), "
          "render differs")

    # 2. Resume re-makes a removed scene byte-identically.
    corpus = os.path.join(work, "corpus-bundled")
    os.remove(os.path.join(corpus, "scenes", "000002.rgb"))
    run([wiser, "corpus", "--knowledge", knowledge, "--out", corpus, "--scenes", "6",
         "--frames", "4", "--seed", "3"])
    assert digest_tree(corpus) == outputs["bundled"], "resumed corpus differs"
    print("ok: resume re-makes the removed scene identically")

    # 3. A tiny training run.
    weights = os.path.join(work, "weights")
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    tiny = ["--corpus", corpus, "--knowledge", knowledge, "--steps", "100", "--batch", "32",
            "--locator-batch", "8", "--val-scenes", "1", "--eval-every", "100", "--locator-width", "8",
            "--colour-width", "8", "--picture-width", "8", "--text-width", "32", "--text-layers", "1",
            "--max-pieces", "3000"]
    for out in (weights, weights + "-again"):
        run([PY, os.path.join(ROOT, "mini", "train.py"), "--out", out] + tiny, env=env, timeout=300)
    states = [json.load(open(os.path.join(out, "manifest.json")))["state_sha256"]
              for out in (weights, weights + "-again")]
    assert states[0] == states[1], f"two runs with one seed gave different weights: {states}"
    print(f"ok: deterministic from the seed (weights {states[0][:16]} twice)")
    log = [json.loads(line) for line in open(os.path.join(weights, "train_log.jsonl"))]
    totals = [e["total"] for e in log if "total" in e]
    assert len(totals) >= 2 and totals[-1] < totals[0], f"loss did not fall: {totals}"
    print(f"ok: loss fell {totals[0]:.3f} -> {totals[-1]:.3f}")
    manifest = json.load(open(os.path.join(weights, "manifest.json")))
    for key in ("weights_sha256", "seed", "revision", "knowledge_sources", "wall_time_s",
                "final_losses", "command"):
        assert key in manifest, f"manifest lacks {key}"
    assert os.path.getsize(os.path.join(weights, "loss.png")) > 1000
    check = (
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
    run([PY, "-c", check, os.path.join(weights, "wiser-mini.pt")], env=env)
    print("ok: the exported module embeds texts and clips")

    # The knowledge second hop: chosen on the training split, set in the weights in place.
    run([PY, os.path.join(ROOT, "mini", "second_hop.py"), "--weights", os.path.join(weights, "wiser-mini.pt"),
         "--knowledge", knowledge, "--wiser", wiser], env=env, timeout=300)
    hop = json.load(open(os.path.join(weights, "manifest.json")))["second_hop"]
    assert hop["entries"] > 1000 and len(hop["grid"]) > 1 and 0.0 <= hop["alpha"] <= 1.0, hop
    assert any(r["alpha"] == 1.0 for r in hop["grid"]), "the grid lacks the text tower alone"
    assert json.load(open(os.path.join(weights, "manifest.json")))["weights_sha256"] == hashlib.sha256(
        open(os.path.join(weights, "wiser-mini.pt"), "rb").read()).hexdigest()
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
    out = run([PY, "-c", check_hop, os.path.join(weights, "wiser-mini.pt"), knowledge], env=env).stdout.split()
    print(f"ok: second hop set (alpha {hop['alpha']}, beta {hop['beta']}); an entry's own longest "
          f"gloss finds it {out[0]} of {out[1]} times")

    # The contamination report on the committed corpus configuration (a smaller sample).
    report = os.path.join(work, "contamination.json")
    out = run([PY, os.path.join(ROOT, "mini", "contamination.py"), "--knowledge", knowledge,
               "--samples", "3000", "--out", report], timeout=300).stdout
    rows = json.load(open(report))["phrases"]
    kinds = {r["kind"] for r in rows}
    assert kinds == {"cube_colour", "cube_position", "picture_literal", "picture_knowledge"}, kinds
    assert all(r["distance"] >= 0 and isinstance(r["unknown_words"], list) for r in rows)
    assert "cube_position" in out, out
    print(f"ok: contamination report on {len(rows)} test phrases")

    # 4. The world model on a few demonstrations.
    demos = os.path.join(work, "demos")
    run([wiser, "demos", "--out", demos, "--split", "train", "--categories", "animal",
         "--filter", "animal/(0|7)$", "--jobs", "2",
         "--picture-cache", os.path.join(work, "pictures")], timeout=300)
    gwm_out = os.path.join(work, "gwm")
    run([PY, os.path.join(ROOT, "mini", "gwm.py"), "--demos", demos, "--mini",
         os.path.join(weights, "wiser-mini.pt"), "--out", gwm_out, "--steps", "50", "--batch", "16",
         "--val-categories", "0"], env=env, timeout=300)
    log = [json.loads(line) for line in open(os.path.join(gwm_out, "train_log.jsonl"))]
    totals = [e["total"] for e in log if "total" in e]
    assert len(totals) >= 2 and totals[-1] < totals[0], f"GWM loss did not fall: {totals}"
    manifest = json.load(open(os.path.join(gwm_out, "manifest.json")))
    assert manifest["mini_weights_sha256"] and manifest["demos_sha256"], manifest
    print(f"ok: GWM loss fell {totals[0]:.3f} -> {totals[-1]:.3f}")
    run_dir = os.path.join(work, "gwm-run")
    run([wiser, "eval", "--policy", "gwm-mpc", "--backend", "mini", "--backend-weights",
         os.path.join(gwm_out, "wiser-gwm.pt"), "--split", "test", "--filter", "animal/4$",
         "--run-dir", run_dir, "--frames=false", "--picture-cache", os.path.join(work, "pictures")],
        env=env, timeout=300)
    header = json.load(open(os.path.join(run_dir, "run.json")))
    backend = header["context"]["policy"]["parameters"]["backend"]
    assert backend["backend"] == "mini" and backend["privileged"] is False, backend
    assert backend["weights_sha256"].endswith(manifest["weights_sha256"]), backend
    assert header["context"]["policy"]["parameters"]["compares_with"] == "GWM-MPC"
    print("ok: gwm-mpc ran an episode with the world model; run.json names its digest")
    print("PASS")


if __name__ == "__main__":
    main()
