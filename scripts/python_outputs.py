"""The tables the Python package returns, written out for comparing two builds
(scripts/outputs.sh calls it where its interpreter imports syncsweep): `run` in memory, into
CSV and Parquet files read back, a shard, and a trace; each as its identity line, its count
of run records, its schema and its rows."""
import os
import re
import sys
import tempfile

import syncsweep

out = sys.argv[1]


def dump(name, table):
    meta = table.schema.metadata or {}
    runs = [r for r in meta.get(b"syncsweep.runs", b"").decode().splitlines() if r.strip()]
    with open(os.path.join(out, name), "w") as f:
        tag = meta.get(b"syncsweep.tag", b"").decode()
        f.write(re.sub(r" commit=\S+", " commit=-", tag) + "\n")
        f.write(f"run records: {len(runs)}\n")
        for field in table.schema:
            f.write(f"{field.name}: {field.type}\n")
        for row in table.to_pylist():
            f.write(repr(list(row.values())) + "\n")


with tempfile.TemporaryDirectory() as tmp:
    for sweep in ["paper", "disturbance", "robustness", "topology_crn"]:
        path = f"sweeps/{sweep}.toml"
        dump(f"py_{sweep}.txt", syncsweep.run(path, engine="cpu"))
        for ext in ["csv", "parquet"]:
            f = os.path.join(tmp, f"{sweep}.{ext}")
            syncsweep.run(path, engine="cpu", out=f)
            dump(f"py_{sweep}_{ext}.txt", syncsweep.read(f))
    dump("py_shard.txt", syncsweep.run("sweeps/topology.toml", engine="cpu", shard="1/3"))
    dump("py_trace.txt", syncsweep.trace("sweeps/paper.toml", row=1, engine="cpu", every=10))
    dump("py_dict.txt", syncsweep.run({"network": {"robots": 3, "topology": ["ring", "star"]},
                                       "integrator": {"duration": 0.5},
                                       "initial": {"kind": "random"}}, engine="cpu"))
    print(syncsweep.provenance(syncsweep.run("sweeps/paper.toml", engine="cpu"))["sweep"])
