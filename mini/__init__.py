"""wiser-mini: the small text-and-image model that scores plans inside wiser (mini/README.md).

A package: run its programs from the repository root as modules, e.g.
`/usr/bin/python3 -m mini.train --help`. The modules import each other as `mini.<name>`; the
chunk policy (policies/python/examples/chunk_policy) reuses `mini.provenance` and `mini.pooling`.
"""
