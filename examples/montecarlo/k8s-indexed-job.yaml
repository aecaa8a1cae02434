# A Monte Carlo campaign as a Kubernetes Indexed Job, then the merge.
#
#   kubectl apply -f examples/montecarlo/k8s-indexed-job.yaml -l step=shards
#   kubectl wait --for=condition=complete --timeout=2h job/quadsitl-mc-hover
#   kubectl apply -f examples/montecarlo/k8s-indexed-job.yaml -l step=merge
#   kubectl logs job/quadsitl-mc-hover-merge
#
# Each pod flies shard JOB_COMPLETION_INDEX of `completions` (`--shards` must equal it:
# the environment gives only the index) into the shared volume. A shard whose trials failed
# exits 1 with its results written: that is a result, not a crash, so the pod succeeds and
# the merge reports it. Bad input (exit 2) fails the whole Job at once, as retrying cannot
# help. The image is one with `quadsitl` on its PATH; the claim a ReadWriteMany volume.
apiVersion: batch/v1
kind: Job
metadata:
  name: quadsitl-mc-hover
  labels:
    app: quadsitl-mc
    step: shards
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 3
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: shard
          operator: In
          values: [2]
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: quadsitl:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              quadsitl montecarlo --trials 10000 --scenario hover --duration 20
              --sensors default --seed 1 --shards 16 --threads 4
              --out /results/mc-hover/shard-$JOB_COMPLETION_INDEX;
              code=$?; [ "$code" -eq 1 ] && exit 0; exit "$code"
          resources:
            requests:
              cpu: "4"
            limits:
              cpu: "4"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: quadsitl-mc-results
---
# The merge, once every index has completed. Exit 0: every trial passed, 1: some failed,
# 2: a shard missing, twice, or of another campaign (the message names it).
apiVersion: batch/v1
kind: Job
metadata:
  name: quadsitl-mc-hover-merge
  labels:
    app: quadsitl-mc
    step: merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: quadsitl:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              quadsitl montecarlo merge /results/mc-hover/shard-*
              --out /results/mc-hover/merged
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: quadsitl-mc-results
