# Headless: clients resolve every pod (dns:///graspd.<ns>.svc.cluster.local:50051) and balance
# with round_robin. A ClusterIP would pin each long-lived HTTP/2 connection to one pod.
apiVersion: v1
kind: Service
metadata:
  name: graspd
spec:
  clusterIP: None
  selector: {app: graspd}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
