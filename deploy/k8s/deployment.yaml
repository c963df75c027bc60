apiVersion: apps/v1
kind: Deployment
metadata:
  name: graspd
  labels: {app: graspd}
spec:
  replicas: 2
  selector:
    matchLabels: {app: graspd}
  template:
    metadata:
      labels: {app: graspd}
    spec:
      terminationGracePeriodSeconds: 30
      containers:
        - name: graspd
          image: graspd:dev
          args: ["--listen", "0.0.0.0:50051", "--models", "/models"]
          ports:
            - {name: grpc, containerPort: 50051}
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {memory: 4Gi}
          # Native gRPC probes (GA in Kubernetes 1.27) against grpc.health.v1.
          readinessProbe:
            grpc: {port: 50051, service: "grasp.v1.GraspPlanner"}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            failureThreshold: 3
          volumeMounts:
            - {name: models, mountPath: /models, readOnly: true}
      volumes:
        - name: models
          persistentVolumeClaim: {claimName: graspd-models, readOnly: true}
