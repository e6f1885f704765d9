# A sharded `advisor sweep` on Kubernetes: an Indexed Job whose pod with completion index I
# runs shard I/N (JOB_COMPLETION_INDEX, 0-based, as `--shard` expects), writing its part file
# to a shared volume, and a merge Job that waits for the N parts and writes the unsharded
# sweep's bytes next to them (`advisor merge`: refuses parts of another sweep, names missing
# shards).
#
#   kubectl apply -f deploy/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete --timeout=2h job/advisor-merge
#   kubectl cp <a pod mounting advisor-sweep-data>:/data/all.csv all.csv
#
# The image: any image with `advisor` on PATH and /bin/sh, e.g. debian:bookworm-slim with
# target/release/advisor copied to /usr/local/bin. Push it where the cluster can pull it and
# set `image:` below. The volume must be ReadWriteMany (NFS, CephFS, a cloud file share): the
# shards run on different nodes.
#
# To change the sweep: edit `sweep-flags` and `problem.toml` below. To change the shard count,
# change `completions` (and `parallelism`) of advisor-sweep AND `shards` in the ConfigMap:
# they must be equal (deploy/k8s/simulate-local.py checks it).
#
# Checked locally, without a cluster, by deploy/k8s/simulate-local.py: it runs the commands of
# this file for every completion index, then the merge, and compares the bytes with the
# unsharded sweep.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: advisor-sweep-data
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests:
      storage: 1Gi
  # storageClassName: nfs-client
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: advisor-sweep
data:
  # The shard count N: equal to the Job's completions.
  shards: "4"
  # Fig. 5-7 style: t_sp = 0, pulse 10 -> 210 ms, 100 masses x 100 openings = 10 000 points.
  sweep-flags: "--problem /config/problem.toml --mass 17kg..57kg:100 --opening 0.12mm..0.52mm:100"
  problem.toml: |
    # Paper Figs. 5-7 (problems/figs5-7.toml without its [sweep] table: the flags set the grid).
    response_time = "0 ms"
    pulse_on = "10 ms"
    pulse_off = "210 ms"
  shard.sh: |
    # One shard: written under a temporary name, renamed when complete, so that a killed pod
    # leaves no part and the merge names its shard as missing.
    set -eu
    i=$JOB_COMPLETION_INDEX
    mkdir -p "$DATA/parts"
    # SWEEP_FLAGS is split into words on purpose.
    advisor sweep $SWEEP_FLAGS --shard "$i/$SHARDS" --out "$DATA/parts/part-$i.part.tmp"
    mv -f "$DATA/parts/part-$i.part.tmp" "$DATA/parts/part-$i.part"
    echo "shard $i/$SHARDS -> $DATA/parts/part-$i.part"
  merge.sh: |
    # Wait until the N parts exist (at most WAIT_S seconds), then merge. Past the wait the
    # merge still runs, and exits 1 naming the missing shards.
    set -eu
    waited=0
    while [ "$(ls "$DATA"/parts/part-*.part 2>/dev/null | wc -l)" -lt "$SHARDS" ] && [ "$waited" -lt "$WAIT_S" ]; do
      sleep 10
      waited=$((waited + 10))
    done
    advisor merge "$DATA"/parts/part-*.part --out "$DATA/all.csv"
    echo "merged $SHARDS parts -> $DATA/all.csv"
---
apiVersion: batch/v1
kind: Job
metadata:
  name: advisor-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  # A failed index is retried on its own (Kubernetes >= 1.29; older clusters: backoffLimit).
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: advisor:0.1.0
          command: ["/bin/sh", "/config/shard.sh"]
          env:
            # JOB_COMPLETION_INDEX (0..completions-1) is set by Kubernetes for Indexed Jobs.
            - name: DATA
              value: /data
            - name: SHARDS
              valueFrom:
                configMapKeyRef: {name: advisor-sweep, key: shards}
            - name: SWEEP_FLAGS
              valueFrom:
                configMapKeyRef: {name: advisor-sweep, key: sweep-flags}
            # One thread per pod, one CPU requested: the cluster spreads the shards.
            - name: RAYON_NUM_THREADS
              value: "1"
          resources:
            requests: {cpu: "1", memory: 32Mi}
            limits: {memory: 128Mi}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: config, mountPath: /config}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: advisor-sweep-data}
        - name: config
          configMap: {name: advisor-sweep}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: advisor-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: advisor:0.1.0
          command: ["/bin/sh", "/config/merge.sh"]
          env:
            - name: DATA
              value: /data
            - name: SHARDS
              valueFrom:
                configMapKeyRef: {name: advisor-sweep, key: shards}
            - name: WAIT_S
              value: "7200"
          resources:
            requests: {cpu: "100m", memory: 32Mi}
            limits: {memory: 128Mi}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: config, mountPath: /config}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: advisor-sweep-data}
        - name: config
          configMap: {name: advisor-sweep}
