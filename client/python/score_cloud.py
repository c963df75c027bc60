#!/usr/bin/python3
"""Minimal Python client for graspd: send a PCD/XYZ cloud to ScoreGrasps, print the grasps.

    /usr/bin/python3 client/python/score_cloud.py --target 127.0.0.1:50051 --cloud tests/data/krylon.pcd

Needs Debian's python3-grpcio and python3-protobuf (scripts/install-deps.sh installs them) and
generates the grasp.v1 stubs on first use into client/python/gen/ with protoc and
grpc_python_plugin (both from Debian's protobuf-compiler-grpc).
"""
import argparse
import os
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
GEN = os.environ.get("GRASPD_PY_GEN", os.path.join(HERE, "gen"))


def ensure_stubs():
    """Generate Python stubs for proto/grasp/v1/*.proto when missing or stale."""
    proto_dir = os.path.join(ROOT, "proto")
    protos = sorted(os.path.join("grasp", "v1", f)
                    for f in os.listdir(os.path.join(proto_dir, "grasp", "v1")) if f.endswith(".proto"))
    marker = os.path.join(GEN, "grasp", "v1", "grasp_planner_pb2_grpc.py")
    newest = max(os.path.getmtime(os.path.join(proto_dir, p)) for p in protos)
    if not os.path.exists(marker) or os.path.getmtime(marker) < newest:
        os.makedirs(GEN, exist_ok=True)
        subprocess.check_call(["protoc", "-I", proto_dir, "--python_out=" + GEN, "--grpc_out=" + GEN,
                               "--plugin=protoc-gen-grpc=/usr/bin/grpc_python_plugin"] + protos)
    sys.path.insert(0, GEN)


def read_points(path):
    """x y z from an ASCII PCD or a whitespace XYZ file (use graspctl for binary PCD / PLY)."""
    pts, in_data, viewpoint = [], not path.endswith(".pcd"), (0.0, 0.0, 0.0)
    with open(path) as f:
        for line in f:
            tok = line.split()
            if not tok or tok[0].startswith("#"):
                continue
            if not in_data:
                if tok[0] == "VIEWPOINT":
                    viewpoint = tuple(float(v) for v in tok[1:4])
                if tok[0] == "DATA":
                    if tok[1] != "ascii":
                        raise SystemExit("only ASCII PCD is read here; got DATA " + tok[1])
                    in_data = True
                continue
            pts.append(tuple(float(v) for v in tok[:3]))
    return pts, viewpoint


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--target", default="127.0.0.1:50051")
    ap.add_argument("--cloud", required=True)
    ap.add_argument("--task", default="")
    ap.add_argument("--top", type=int, default=5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=10.0, help="deadline [s]")
    args = ap.parse_args()

    ensure_stubs()
    import grpc
    from grasp.v1 import grasp_planner_pb2 as pb
    from grasp.v1 import grasp_planner_pb2_grpc as rpc
    from grasp.v1 import point_cloud_pb2

    pts, vp = read_points(args.cloud)
    cloud = point_cloud_pb2.PointCloud(frame_id="camera")
    cloud.viewpoint.x, cloud.viewpoint.y, cloud.viewpoint.z = vp
    cloud.packed.xyz = b"".join(struct.pack("<3f", *p) for p in pts)  # little-endian float32
    req = pb.ScoreGraspsRequest(cloud=cloud, task=args.task, max_grasps=args.top, seed=args.seed)

    opts = [("grpc.max_send_message_length", 128 << 20), ("grpc.max_receive_message_length", 128 << 20)]
    with grpc.insecure_channel(args.target, options=opts) as ch:
        try:
            resp = rpc.GraspPlannerStub(ch).ScoreGrasps(req, timeout=args.timeout)
        except grpc.RpcError as e:
            print("ScoreGrasps failed: %s: %s" % (e.code().name, e.details()), file=sys.stderr)
            return 1
    print("frame %s, gripper %s, %d grasps" % (resp.frame_id, resp.gripper.name, len(resp.grasps)))
    for g in resp.grasps:
        p, a = g.position, g.approach
        print("id %4d  pos (%.4f %.4f %.4f)  approach (%.3f %.3f %.3f)  width %.4f  score %.3f" %
              (g.id, p.x, p.y, p.z, a.x, a.y, a.z, g.width_m, g.scores.geometric_score))
    for a in resp.absent_scores:
        print("absent: %s: %s" % (a.score, a.reason))
    return 0 if resp.grasps else 2


if __name__ == "__main__":
    sys.exit(main())
