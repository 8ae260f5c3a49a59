# Merges the pieces of render-job.yaml once it is complete. traco refuses (exit 2, nothing
# written) unless the pieces are one frame, all of one render, without overlap or gap.
apiVersion: batch/v1
kind: Job
metadata:
  name: traco-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: traco
          image: traco:latest
          command: ["sh", "-c"]
          args:
            # The 8 pieces by name, not a glob: pieces left from an earlier run with more of
            # them would overlap these.
            - traco merge $(seq -f /frames/showcase/piece-%g.exr 0 7) -o /frames/showcase/frame.png
          volumeMounts:
            - name: frames
              mountPath: /frames
      volumes:
        - name: frames
          persistentVolumeClaim:
            claimName: traco-frames
