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
            - >-
              cd /frames/showcase &&
              traco merge piece-0.exr piece-1.exr piece-2.exr piece-3.exr piece-4.exr
              piece-5.exr piece-6.exr piece-7.exr -o frame.png
          volumeMounts:
            - name: frames
              mountPath: /frames
      volumes:
        - name: frames
          persistentVolumeClaim:
            claimName: traco-frames
