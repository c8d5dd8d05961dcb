# A quadplan bench as a Kubernetes indexed Job: each of the `completions`
# pods runs one shard (`--shard auto` reads JOB_COMPLETION_INDEX, which the
# Job controller sets, and QUADPLAN_SHARD_COUNT, which must equal
# spec.completions) into /results/shard-<index> on a shared volume.
#
#   kubectl apply -f docs/cluster/bench-job.yaml
#   kubectl wait --for=condition=complete job/quadplan-bench --timeout=4h
#
# then merge, in any pod that mounts the volume:
#
#   quadplan-cli bench merge /results/shard-* --out /results/merged
#
# The image is yours: one with quadplan-cli on the PATH (e.g. built with
# `cargo install --path crates/cli`) and the problem files under /problems.
apiVersion: batch/v1
kind: Job
metadata:
  name: quadplan-bench
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: bench
          image: registry.example.org/quadplan:0.1.0
          command: ["quadplan-cli"]
          args:
            - bench
            - /problems/wall.toml
            - /problems/window.toml
            - --planners=global-local,rrt,sst,rrt+sqp
            - --seeds=10
            - --time-limit=10
            - --threads=2
            - --shard=auto
            - --quiet
            - --out=/results/shard-$(JOB_COMPLETION_INDEX)
          env:
            - name: QUADPLAN_SHARD_COUNT
              value: "8" # = spec.completions
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: quadplan-results
