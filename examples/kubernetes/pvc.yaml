# The shared volume the pieces are written to and merged from: ReadWriteMany, so that pods on
# any node see it.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: traco-frames
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
