# syncsweep on Kubernetes: one shard per index of an Indexed Job, outputs on a
# shared volume, then a merge Job. See deploy/README.md ("Kubernetes Indexed Job").
#
#   kubectl create configmap syncsweep-sweep --from-file=deploy/slurm/example.toml
#   kubectl apply -f deploy/k8s/indexed-job.yaml
#   kubectl wait --for=condition=complete job/syncsweep-merge --timeout=2h
#   kubectl logs job/syncsweep-merge
#
# To change the number of shards, change BOTH `completions`/`parallelism` of the
# Indexed Job and SYNCSWEEP_SHARDS (in both Jobs): N must be the same everywhere.
# To run another sweep, change SWEEP_FILE and RUN (both Jobs) and the ConfigMap.
# The image must contain /usr/local/bin/syncsweep and /bin/sh (deploy/k8s/Dockerfile).
---
# Shared volume for the shards and the merged CSV. ReadWriteMany needs a storage
# class that supports it (NFS, CephFS, EFS, Filestore, ...). On a one-node cluster
# (kind, minikube, k3s) ReadWriteOnce works too, as all pods share the node.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: syncsweep-runs
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: syncsweep
  labels: {app: syncsweep}
spec:
  completionMode: Indexed      # each pod gets JOB_COMPLETION_INDEX = 0..completions-1
  completions: 4               # = SYNCSWEEP_SHARDS
  parallelism: 4
  backoffLimitPerIndex: 3      # retries per index (Kubernetes >= 1.29; GA in 1.33);
                               # a retried index resumes its shard (--resume)
  template:
    metadata:
      labels: {app: syncsweep}
    spec:
      restartPolicy: Never     # required by backoffLimitPerIndex
      containers:
        - name: shard
          image: syncsweep:latest
          imagePullPolicy: IfNotPresent
          env:
            - {name: SYNCSWEEP_SHARDS, value: "4"}    # = completions
            - {name: SWEEP_FILE, value: "example.toml"}
            - {name: RUN, value: "example"}
            - {name: ENGINE, value: "cpu"}            # gpu: see the resources below
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -u
              dir=/runs/$RUN
              mkdir -p "$dir/logs"
              echo "syncsweep shard $JOB_COMPLETION_INDEX/$SYNCSWEEP_SHARDS of $SWEEP_FILE on $(hostname)"
              # --shard auto: K from JOB_COMPLETION_INDEX, N from SYNCSWEEP_SHARDS
              syncsweep run "/sweep/$SWEEP_FILE" -o "$dir/shard-$JOB_COMPLETION_INDEX.csv" \
                --shard auto --resume --engine "$ENGINE" --quiet
              rc=$?
              echo "$rc" > "$dir/logs/shard-$JOB_COMPLETION_INDEX.exit"
              exit $rc
          resources:
            requests: {cpu: "1", memory: 512Mi}
            limits: {memory: 2Gi}
            # For the GPU engine (ENGINE=gpu; the node needs a Vulkan driver):
            # limits: {nvidia.com/gpu: 1, memory: 2Gi}
          volumeMounts:
            - {name: sweep, mountPath: /sweep, readOnly: true}
            - {name: runs, mountPath: /runs}
      volumes:
        - name: sweep
          configMap: {name: syncsweep-sweep}
        - name: runs
          persistentVolumeClaim: {claimName: syncsweep-runs}
---
# The merge: waits until every shard reported exit status 0, then joins them
# with `syncsweep merge` (which refuses gaps, overlaps and mixed sweeps) and
# prints `syncsweep summary`. Gives up after activeDeadlineSeconds (e.g. when an
# index ran out of retries: see `kubectl get job syncsweep -o jsonpath='{.status.failedIndexes}'`).
apiVersion: batch/v1
kind: Job
metadata:
  name: syncsweep-merge
  labels: {app: syncsweep}
spec:
  backoffLimit: 2
  activeDeadlineSeconds: 86400
  template:
    metadata:
      labels: {app: syncsweep}
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: syncsweep:latest
          imagePullPolicy: IfNotPresent
          env:
            - {name: SYNCSWEEP_SHARDS, value: "4"}
            - {name: RUN, value: "example"}
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -u
              dir=/runs/$RUN
              n=$SYNCSWEEP_SHARDS
              while :; do
                done=0; k=0
                while [ $k -lt $n ]; do
                  [ "$(cat "$dir/logs/shard-$k.exit" 2>/dev/null)" = 0 ] && done=$((done + 1))
                  k=$((k + 1))
                done
                [ $done -eq $n ] && break
                echo "waiting for shards: $done of $n done"
                sleep 10
              done
              files=""; k=0
              while [ $k -lt $n ]; do files="$files $dir/shard-$k.csv"; k=$((k + 1)); done
              syncsweep merge $files -o "$dir/all.csv" --force && syncsweep summary "$dir/all.csv"
          resources:
            requests: {cpu: "100m", memory: 128Mi}
          volumeMounts:
            - {name: runs, mountPath: /runs}
      volumes:
        - name: runs
          persistentVolumeClaim: {claimName: syncsweep-runs}
