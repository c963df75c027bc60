apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: graspd-models
spec:
  accessModes: [ReadOnlyMany]
  resources:
    requests: {storage: 1Gi}
