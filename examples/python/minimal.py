#!/usr/bin/env python3
"""minimal.py: the smallest Python host of skirt (package bindings/python): the built-in body, a tiny
synthetic dataset (short skirt), a tiny training run, one animated pose; prints the point count and
the bounding box. Usage: python minimal.py [work_folder] (default: ./skirt-minimal-py)."""
import sys

import skirt

# Small enough for a CPU in seconds; the keys are those of skirt.config().
TINY = {
    "batch": 2,
    "scan_points": 800,
    "coarse": {"query_res": 32, "epochs": 1, "code_dim": 16, "width": 32},
    "fine": {"query_res": 32, "epochs": 1, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
             "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 10},
    "field": {"res_xy": 16, "res_z": 8},
}


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else "skirt-minimal-py"
    with skirt.Context() as ctx, skirt.Body.procedural() as body:
        data = skirt.Dataset.synthesize(ctx, folder, outfit="short_skirt", train_frames=2, test_frames=1,
                                        scan_points=2000, use_bvh=False)
        avatar = skirt.Avatar.train(ctx, data, overrides=TINY)
        pose, _trans = data.pose("test", 0, joints=body.num_joints)
        points, _normals = avatar.animate(ctx, pose, body=body)
        lo, hi = points[0].min(axis=0), points[0].max(axis=0)
        print(f"points {points.shape[1]}")
        print("bbox min %.4f %.4f %.4f max %.4f %.4f %.4f" % (*lo, *hi))


if __name__ == "__main__":
    try:
        main()
    except skirt.SkirtError as e:
        sys.exit(f"skirt error: {e}")
