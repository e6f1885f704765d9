#!/usr/bin/env python3
"""Run deploy/k8s/sweep-job.yaml without a cluster, and check it.

What a cluster would do, taken from the manifest (nothing here repeats the sweep's flags):

* the ConfigMap's keys become files of a local directory, as the `configMap` volume would
  mount them; the PersistentVolumeClaim becomes another local directory, shared by all pods;
* every container's `mountPath` is mapped to its local directory, in the container's command
  and in its environment values (plain `value`s and `configMapKeyRef`s resolved from the
  ConfigMap);
* the Indexed Job's container runs once per completion index 0..completions-1, with
  JOB_COMPLETION_INDEX set as Kubernetes sets it, `parallelism` pods at a time;
* then the merge Job's container runs.

Then the merged file is compared byte for byte with the unsharded `advisor sweep` of the same
flags. Also checked: completionMode is Indexed, the ConfigMap's `shards` equals `completions`.

    deploy/k8s/simulate-local.py [MANIFEST]      # exit 0 when the bytes match

Needs python3 with PyYAML (Debian: python3-yaml) and cargo (it builds the release binary and
puts it first on PATH, where the image would have `advisor`).
"""

import os
import shlex
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

try:
    import yaml
except ImportError:
    sys.exit("simulate-local: needs PyYAML (apt-get install python3-yaml)")

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target")) / "release"


def say(msg):
    print(f"[simulate-local {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def fail(msg):
    say(f"FAIL: {msg}")
    sys.exit(1)


def load(manifest):
    docs = [d for d in yaml.safe_load_all(manifest.read_text()) if d]
    by_kind = {}
    for d in docs:
        by_kind.setdefault(d["kind"], []).append(d)
    config_maps = {c["metadata"]["name"]: c.get("data", {}) for c in by_kind.get("ConfigMap", [])}
    claims = {c["metadata"]["name"] for c in by_kind.get("PersistentVolumeClaim", [])}
    jobs = by_kind.get("Job", [])
    indexed = [j for j in jobs if j["spec"].get("completionMode") == "Indexed"]
    others = [j for j in jobs if j["spec"].get("completionMode") != "Indexed"]
    if len(indexed) != 1 or len(others) != 1:
        fail(f"expected one Indexed Job and one merge Job, found {len(indexed)} and {len(others)}")
    return config_maps, claims, indexed[0], others[0]


class Pod:
    """One container of a Job's pod template, with its volumes mapped to local directories."""

    def __init__(self, job, config_maps, claims, root):
        spec = job["spec"]["template"]["spec"]
        (self.container,) = spec["containers"]
        self.name = job["metadata"]["name"]
        volumes = {v["name"]: v for v in spec.get("volumes", [])}
        self.paths = {}  # mountPath -> local directory
        self.config_maps = config_maps
        for m in self.container.get("volumeMounts", []):
            v = volumes[m["name"]]
            if "configMap" in v:
                name = v["configMap"]["name"]
                local = root / "configmap" / name
                local.mkdir(parents=True, exist_ok=True)
                for key, text in config_maps[name].items():
                    (local / key).write_text(text)
            elif "persistentVolumeClaim" in v:
                name = v["persistentVolumeClaim"]["claimName"]
                if name not in claims:
                    fail(f"{self.name}: claim {name} is not in the manifest")
                local = root / "pvc" / name
                local.mkdir(parents=True, exist_ok=True)
            else:
                fail(f"{self.name}: volume {m['name']} is neither a configMap nor a claim")
            self.paths[m["mountPath"].rstrip("/")] = str(local)

    def local(self, text):
        """`text` with every mountPath (followed by / or the end of a word) made local."""
        for mount, local in sorted(self.paths.items(), key=lambda p: -len(p[0])):
            out, i = [], 0
            while (j := text.find(mount, i)) >= 0:
                end = j + len(mount)
                at_word = j == 0 or text[j - 1] in " =\"'"
                if at_word and (end == len(text) or text[end] in "/ \"'"):
                    out.append(text[i:j] + local)
                else:
                    out.append(text[i:end])
                i = end
            text = "".join(out) + text[i:]
        return text

    def env(self):
        env = {}
        for e in self.container.get("env", []):
            if "value" in e:
                value = e["value"]
            else:
                ref = e["valueFrom"]["configMapKeyRef"]
                value = self.config_maps[ref["name"]][ref["key"]]
            env[e["name"]] = self.local(str(value))
        return env

    def run(self, extra_env, log):
        command = [self.local(c) for c in self.container["command"] + self.container.get("args", [])]
        env = dict(os.environ)
        env["PATH"] = f"{BIN}:{env['PATH']}"
        env.update(self.env())
        env.update(extra_env)
        with open(log, "w") as out:
            done = subprocess.run(command, env=env, stdout=out, stderr=subprocess.STDOUT)
        return done.returncode, command


def main():
    manifest = Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "deploy" / "k8s" / "sweep-job.yaml"
    config_maps, claims, sweep_job, merge_job = load(manifest)
    spec = sweep_job["spec"]
    completions, parallelism = spec["completions"], spec.get("parallelism", 1)
    say(f"{manifest.name}: Indexed Job {sweep_job['metadata']['name']} with {completions} completions "
        f"({parallelism} at a time), then Job {merge_job['metadata']['name']}")
    say("building advisor (release)")
    subprocess.run(["cargo", "build", "--release", "--locked", "--quiet"], cwd=REPO, check=True)
    with tempfile.TemporaryDirectory(prefix="advisor-k8s.") as tmp:
        root = Path(tmp)
        shard_pod = Pod(sweep_job, config_maps, claims, root)
        merge_pod = Pod(merge_job, config_maps, claims, root)
        env = shard_pod.env()
        if int(env.get("SHARDS", -1)) != completions:
            fail(f"SHARDS={env.get('SHARDS')} differs from completions={completions}")
        start = time.time()

        def index(i):
            return i, *shard_pod.run({"JOB_COMPLETION_INDEX": str(i)}, root / f"shard-{i}.log")

        with ThreadPoolExecutor(max_workers=parallelism) as pool:
            for i, code, command in pool.map(index, range(completions)):
                say(f"index {i}: JOB_COMPLETION_INDEX={i} {shlex.join(command)} -> exit {code}")
                say(f"  {(root / f'shard-{i}.log').read_text().strip()}")
                if code:
                    fail(f"index {i} failed")
        say(f"{completions} shards in {time.time() - start:.1f} s")
        code, command = merge_pod.run({}, root / "merge.log")
        say(f"merge: {shlex.join(command)} -> exit {code}")
        say(f"  {(root / 'merge.log').read_text().strip()}")
        if code:
            fail("the merge failed")
        # The unsharded sweep of the same flags, as the shards saw them.
        flags = shlex.split(env["SWEEP_FLAGS"])
        data = Path(env["DATA"])
        whole = root / "unsharded.csv"
        subprocess.run([BIN / "advisor", "sweep", *flags, "--out", whole], check=True)
        merged = (data / "all.csv").read_bytes()
        if merged != whole.read_bytes():
            fail(f"{data / 'all.csv'} differs from the unsharded sweep")
        lines = merged.count(b"\n")
        say(f"all.csv == unsharded sweep, byte for byte ({len(merged)} bytes, {lines} lines)")
    say("PASS")


if __name__ == "__main__":
    main()
