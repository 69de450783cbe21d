"""Checks a GeoJSON file against the rules Nav2's Route Server reads it by
(nav2_route's GeoJsonGraphFileLoader, Apache-2.0; restated here, not copied): Point
features are nodes, LineString / MultiLineString features are edges, other features are
ignored; there must be nodes and edges; every node has an unsigned integer `id` and
`[x, y]` coordinates, a string `frame` if any; every edge has unsigned integer `id`,
`startid` and `endid` naming nodes, a number `cost` and a boolean `overridable` if any;
`metadata` holds only numbers, booleans, strings, arrays of those, and objects of the
same (the loader throws on anything else, null included); ids are unique across nodes and
edges (the Route Server's README). Prints {"nodes", "edges", "problems"} as JSON.
"""
import json
import sys


def unsigned(v):
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def primitive(v):
    return isinstance(v, (int, float, str, bool)) and v is not None


def metadata_problems(value, where):
    if not isinstance(value, dict):
        return [f"{where}: metadata is not an object"]
    out = []
    for key, v in value.items():
        if isinstance(v, dict):
            out += metadata_problems(v, f"{where}.{key}")
        elif isinstance(v, list):
            if not all(primitive(x) for x in v):
                out.append(f"{where}.{key}: an array of something other than numbers, booleans or strings")
        elif not primitive(v):
            out.append(f"{where}.{key}: {v!r} is not a number, boolean or string")
    return out


def main(path):
    with open(path) as f:
        graph = json.load(f)
    problems = []
    nodes, edges = [], []
    for i, feature in enumerate(graph.get("features", [])):
        kind = (feature.get("geometry") or {}).get("type")
        if kind == "Point":
            nodes.append((i, feature))
        elif kind in ("LineString", "MultiLineString"):
            edges.append((i, feature))
    if not nodes or not edges:
        problems.append("no nodes or no edges")
    ids = {}
    node_ids = set()
    for i, node in nodes:
        p = node.get("properties") or {}
        if not unsigned(p.get("id")):
            problems.append(f"feature {i}: node id {p.get('id')!r} is not an unsigned integer")
            continue
        c = node["geometry"].get("coordinates")
        if not (isinstance(c, list) and len(c) >= 2 and all(isinstance(x, (int, float)) for x in c[:2])):
            problems.append(f"node {p['id']}: coordinates {c!r}")
        if "frame" in p and not isinstance(p["frame"], str):
            problems.append(f"node {p['id']}: frame {p['frame']!r} is not a string")
        if "metadata" in p:
            problems += metadata_problems(p["metadata"], f"node {p['id']}")
        ids.setdefault(p["id"], []).append("node")
        node_ids.add(p["id"])
    for i, edge in edges:
        p = edge.get("properties") or {}
        bad = [k for k in ("id", "startid", "endid") if not unsigned(p.get(k))]
        if bad:
            problems.append(f"feature {i}: edge {', '.join(bad)} not unsigned integers")
            continue
        for k in ("startid", "endid"):
            if p[k] not in node_ids:
                problems.append(f"edge {p['id']}: {k} {p[k]} is no node")
        if "cost" in p and not isinstance(p["cost"], (int, float)):
            problems.append(f"edge {p['id']}: cost {p['cost']!r}")
        if "overridable" in p and not isinstance(p["overridable"], bool):
            problems.append(f"edge {p['id']}: overridable {p['overridable']!r}")
        if "metadata" in p:
            problems += metadata_problems(p["metadata"], f"edge {p['id']}")
        ids.setdefault(p["id"], []).append("edge")
    problems += [f"id {i} is used by {len(kinds)} features ({', '.join(kinds)})" for i, kinds in ids.items() if len(kinds) > 1]
    print(json.dumps({"nodes": len(nodes), "edges": len(edges), "problems": problems[:50]}))


if __name__ == "__main__":
    main(sys.argv[1])
