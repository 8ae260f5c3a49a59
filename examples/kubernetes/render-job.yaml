# The showcase as 8 pieces on Kubernetes: an Indexed Job whose pods each render one tile
# (JOB_COMPLETION_INDEX → --tile I/8) into a shared volume; merge-job.yaml runs after it.
#   kubectl apply -f pvc.yaml -f render-job.yaml
#   kubectl wait --for=condition=complete job/traco-pieces --timeout=1h
#   kubectl apply -f merge-job.yaml
# The image is any with traco on PATH and the scenes under /scenes (see docs/FARM.md).
apiVersion: batch/v1
kind: Job
metadata:
  name: traco-pieces
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: traco
          image: traco:latest
          resources:
            requests:
              cpu: "1"
          command: ["sh", "-c"]
          args:
            # A new volume is empty, and traco refuses an output whose folder does not exist.
            # Every pod names the backend: nodes that differ would otherwise let `auto` pick
            # differently, and the pieces would not merge.
            - >-
              mkdir -p /frames/showcase &&
              traco render /scenes/showcase.toml --tile "$JOB_COMPLETION_INDEX/8" --threads 1
              --backend cpu --progress json -o /frames/showcase/piece-$JOB_COMPLETION_INDEX.exr
          volumeMounts:
            - name: frames
              mountPath: /frames
      volumes:
        - name: frames
          persistentVolumeClaim:
            claimName: traco-frames
