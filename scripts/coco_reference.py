#!/usr/bin/env python3
"""Generates a detection test case and its COCO metrics as pycocotools computes them.

Writes fixtures/coco/gt.json (sign-understanding ground-truth layout, boxes [cx, cy, w, h]),
fixtures/coco/pred.json (detections, boxes [x1, y1, x2, y2], with scores, some tied) and
fixtures/coco/expected.json (AP and AR from pycocotools' COCOeval at IoU 0.25, 0.5 and
0.75, every area range and maxDets 1/10/100). `signnav eval detection` must reproduce
expected.json within 1e-9 (tests/eval.rs).

Run from the repository root: pip install pycocotools; python3 scripts/coco_reference.py
"""
import json
import random

import numpy as np
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval

rng = random.Random(20261213)
images, annotations, detections = [], [], []
gt_file = []
ann_id = 1
for i in range(40):
    name = f"IMG_{i:04d}.jpg"
    images.append({"id": i + 1, "file_name": name, "width": 1920, "height": 1080})
    boxes = []
    for _ in range(rng.randint(0, 6)):
        # Sizes spanning small (< 32^2), medium and large; some exactly on the 32^2 and 96^2 edges.
        kind = rng.random()
        if kind < 0.1:
            w, h = 32.0, 32.0
        elif kind < 0.15:
            w, h = 96.0, 96.0
        else:
            w, h = rng.uniform(8, 400), rng.uniform(8, 300)
        cx, cy = rng.uniform(w / 2, 1920 - w / 2), rng.uniform(h / 2, 1080 - h / 2)
        boxes.append([cx, cy, w, h])
    gt_file.append({"imagePath": name, "annotation": [{"objectID": k, "boundingBox": b} for k, b in enumerate(boxes)]})
    for cx, cy, w, h in boxes:
        annotations.append({"id": ann_id, "image_id": i + 1, "category_id": 1, "bbox": [cx - w / 2, cy - h / 2, w, h],
                            "area": w * h, "iscrowd": 0})
        ann_id += 1
    # Detections: jittered copies of ground truth (some missed), plus false positives.
    for cx, cy, w, h in boxes:
        if rng.random() < 0.2:
            continue
        for _ in range(rng.choice([1, 1, 1, 2])):
            jx, jy = rng.gauss(0, w * 0.07), rng.gauss(0, h * 0.07)
            sw, sh = w * rng.uniform(0.8, 1.2), h * rng.uniform(0.8, 1.2)
            x1, y1 = cx + jx - sw / 2, cy + jy - sh / 2
            detections.append({"image": name, "bbox": [x1, y1, x1 + sw, y1 + sh], "score": round(rng.random(), 2)})
    for _ in range(rng.randint(0, 4)):
        w, h = rng.uniform(10, 300), rng.uniform(10, 200)
        x1, y1 = rng.uniform(0, 1920 - w), rng.uniform(0, 1080 - h)
        detections.append({"image": name, "bbox": [x1, y1, x1 + w, y1 + h], "score": round(rng.random(), 2)})

coco_gt = COCO()
coco_gt.dataset = {"images": images, "annotations": annotations, "categories": [{"id": 1, "name": "sign"}]}
coco_gt.createIndex()
ids = {im["file_name"]: im["id"] for im in images}
results = []
for d in detections:
    x1, y1, x2, y2 = d["bbox"]
    results.append({"image_id": ids[d["image"]], "category_id": 1, "bbox": [x1, y1, x2 - x1, y2 - y1], "score": d["score"]})
coco_dt = coco_gt.loadRes(results)
ev = COCOeval(coco_gt, coco_dt, "bbox")
ev.params.iouThrs = np.array([0.25, 0.5, 0.75])
ev.evaluate()
ev.accumulate()
prec, rec = ev.eval["precision"], ev.eval["recall"]
areas = ["all", "small", "medium", "large"]
expected = []
for ai, area in enumerate(areas):
    for mi, md in enumerate([1, 10, 100]):
        for ti, iou in enumerate(["0.25", "0.5", "0.75", "mean"]):
            p = prec[:, :, 0, ai, mi] if iou == "mean" else prec[ti, :, 0, ai, mi]
            r = rec[:, 0, ai, mi] if iou == "mean" else rec[ti, 0, ai, mi]
            ap = float(np.mean(p[p > -1])) if (p > -1).any() else -1.0
            ar = float(np.mean(r[r > -1])) if (r > -1).any() else -1.0
            expected.append({"iou": iou, "area": area, "max_dets": md, "ap": ap, "ar": ar})
with open("fixtures/coco/gt.json", "w") as f:
    json.dump(gt_file, f, indent=0)
with open("fixtures/coco/pred.json", "w") as f:
    json.dump(detections, f, indent=0)
with open("fixtures/coco/expected.json", "w") as f:
    json.dump({"generator": "scripts/coco_reference.py", "pycocotools": "COCOeval bbox, iouThrs [0.25, 0.5, 0.75]",
               "metrics": expected}, f, indent=1)
print(f"{len(images)} images, {len(annotations)} boxes, {len(detections)} detections")
