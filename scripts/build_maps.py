#!/usr/bin/env python3
"""Builds the hand-made floor-plan fixtures in maps/ (FORMATS.md section 2).

Each map is laid out by hand below: route nodes, two-way corridors, lifts and stairs,
walls, and signs. A sign either copies a real board of the sign-understanding dataset
(its cues verbatim from gt_annotation.json, and Gemini-2.0-Flash's released reading of
it as `reading`, both named in `metadata.source`), with the corridors laid out so that its
arrows are true, or lists chosen place names whose directions this script computes along
shortest walkable paths. `signnav map check` verifies every cue against the graph.

Run from the repository root: python3 scripts/build_maps.py
The real boards come from fixtures/sign-understanding (the dataset's annotations and
released readings, copied into the repository); SIGN_UNDERSTANDING_DIR points elsewhere.
"""
import ast
import heapq
import json
import math
import os
import sys

DATA = os.environ.get("SIGN_UNDERSTANDING_DIR", os.path.join("fixtures", "sign-understanding"))

SECTORS = ["straight", "straight-left", "left", "back-left", "back", "back-right", "right", "straight-right"]


def load_real_boards():
    with open(os.path.join(DATA, "gt_annotation.json")) as f:
        gt = json.load(f)
    with open(os.path.join(DATA, "gemini-2.0-flash_recognition.json")) as f:
        pred = json.load(f)
    boards = {}
    for image in gt:
        stem = image["imagePath"].rsplit(".", 1)[0]
        for index, ann in enumerate(image["annotation"]):
            boards[(image["imagePath"], index)] = ann
    readings = {}
    for entry in pred:
        crop = os.path.basename(entry["frame_path"]).rsplit(".", 1)[0]
        readings[crop] = ast.literal_eval(entry["voted response"])
    return boards, readings


def cues_from_annotation(ann):
    cues = []
    for key, label in (("text labels", "text"), ("symbol labels", "symbol")):
        for place, d in (ann.get(key) or {}).items():
            cues.append({"place": place, "label": label, "dir": d})
    return cues


def cues_from_reading(reading):
    cues = []
    for key, label in (("T", "text"), ("S", "symbol")):
        for place, d in (reading.get(key) or {}).items():
            d = [x.lower() for x in d] if isinstance(d, (list, tuple)) else d.lower()
            cues.append({"place": place, "label": label, "dir": d})
    return cues


class Map:
    def __init__(self, name, description):
        self.name = name
        self.description = description
        self.nodes = {}  # id -> dict
        self.edges = []  # (id, a, b, cost or None)
        self.signs = []
        self.walls = []
        self.next_edge = 1000
        self.next_sign = 5000
        self.next_wall = 9000

    def node(self, nid, x, y, level=0, name=None, **meta):
        self.nodes[nid] = dict(x=x, y=y, level=level, name=name, meta=meta)

    def corridor(self, *chain, cost=None):
        for a, b in zip(chain, chain[1:]):
            for s, e in ((a, b), (b, a)):
                self.edges.append((self.next_edge, s, e, cost))
                self.next_edge += 1

    def wall(self, *points, level=0):
        self.walls.append((self.next_wall, level, [list(p) for p in points]))
        self.next_wall += 1

    # -- graph queries (same rules as the Rust loader: costs default to straight length)
    def cost(self, edge):
        _, a, b, c = edge
        if c is not None:
            return c
        na, nb = self.nodes[a], self.nodes[b]
        return math.hypot(nb["x"] - na["x"], nb["y"] - na["y"])

    def distances_to(self, targets):
        dist = {n: math.inf for n in self.nodes}
        heap = []
        for t in targets:
            dist[t] = 0.0
            heapq.heappush(heap, (0.0, t))
        incoming = {}
        for e in self.edges:
            incoming.setdefault(e[2], []).append(e)
        while heap:
            d, n = heapq.heappop(heap)
            if d > dist[n]:
                continue
            for e in incoming.get(n, []):
                nd = d + self.cost(e)
                if nd < dist[e[1]]:
                    dist[e[1]] = nd
                    heapq.heappush(heap, (nd, e[1]))
        return dist

    def bearing(self, a, b):
        na, nb = self.nodes[a], self.nodes[b]
        if math.hypot(nb["x"] - na["x"], nb["y"] - na["y"]) <= 0.05:
            return None
        return math.degrees(math.atan2(nb["y"] - na["y"], nb["x"] - na["x"]))

    def path_bearing(self, start, dist):
        node = start
        for _ in range(len(self.nodes)):
            if dist[node] == 0 or not math.isfinite(dist[node]):
                return None
            out = sorted((e for e in self.edges if e[1] == node), key=lambda e: e[0])
            best = min(out, key=lambda e: (self.cost(e) + dist[e[2]], e[0]))
            b = self.bearing(best[1], best[2])
            if b is not None:
                return b
            node = best[2]
        return None

    def place_nodes(self, name):
        return [n for n, v in self.nodes.items() if v["name"] == name]

    def sign(self, junction, came_from, names=None, board=None, symbols=(), offset=1.5):
        """A board at `junction` facing a walker arriving from `came_from`."""
        j, u = self.nodes[junction], self.nodes[came_from]
        facing = math.degrees(math.atan2(u["y"] - j["y"], u["x"] - j["x"]))
        heading = facing + 180.0
        h = math.radians(heading)
        meta = {"kind": "sign", "level": j["level"], "facing_deg": round(facing, 1)}
        if board is not None:
            ann, source, reading = board
            meta["cues"] = cues_from_annotation(ann)
            meta["source"] = source
            if reading is not None:
                meta["reading"] = cues_from_reading(reading)
        else:
            cues = []
            for name, label in [(n, "text") for n in names] + [(n, "symbol") for n in symbols]:
                targets = self.place_nodes(name)
                if not targets:
                    raise SystemExit(f"{self.name}: sign at {junction} names unknown place {name}")
                dist = self.distances_to(targets)
                if dist[junction] == 0:
                    d = "locational"
                else:
                    b = self.path_bearing(junction, dist)
                    off = (b - heading + 540.0) % 360.0 - 180.0
                    d = SECTORS[int(math.floor((off + 360.0 + 22.5) / 45.0)) % 8]
                cues.append({"place": name.upper(), "label": label, "dir": d})
            meta["cues"] = cues
            meta["source"] = {"generator": "scripts/build_maps.py"}
        meta["_junction"], meta["_from"] = junction, came_from
        self.signs.append((self.next_sign, j["x"] + offset * math.cos(h), j["y"] + offset * math.sin(h), meta))
        self.next_sign += 1

    def geojson(self):
        features = []
        for nid in sorted(self.nodes):
            v = self.nodes[nid]
            meta = {"level": v["level"]}
            if v["name"]:
                meta["kind"] = "place"
                meta["name"] = v["name"]
            meta.update(v["meta"])
            features.append({"type": "Feature", "properties": {"id": nid, "frame": "map", "metadata": meta},
                             "geometry": {"type": "Point", "coordinates": [v["x"], v["y"]]}})
        for eid, a, b, c in self.edges:
            na, nb = self.nodes[a], self.nodes[b]
            props = {"id": eid, "startid": a, "endid": b, "metadata": {"type": "action"}}
            if c is not None:
                props["cost"] = c
            features.append({"type": "Feature", "properties": props,
                             "geometry": {"type": "MultiLineString",
                                          "coordinates": [[[na["x"], na["y"]], [nb["x"], nb["y"]]]]}})
        for sid, x, y, meta in self.signs:
            meta = {k: v for k, v in meta.items() if not k.startswith("_")}
            features.append({"type": "Feature", "properties": {"id": sid, "metadata": meta},
                             "geometry": {"type": "Point", "coordinates": [round(x, 3), round(y, 3)]}})
        for wid, level, pts in self.walls:
            features.append({"type": "Feature", "properties": {"id": wid, "metadata": {"kind": "wall", "level": level}},
                             "geometry": {"type": "LineString", "coordinates": pts}})
        return {"type": "FeatureCollection", "name": self.name, "description": self.description, "features": features}


def block(m, x0, y0, x1, y1, level=0):
    """A building block between corridors: a closed wall outline."""
    m.wall((x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0), level=level)


def complete_signage(m, names, symbols, per_sign=5):
    """Boards for every junction approach that has none yet: the nearest places."""
    signed = set()
    for _, x, y, meta in m.signs:
        signed.add((round(x, 1), round(y, 1)))
    have = {(s[3].get("_junction"), s[3].get("_from")) for s in m.signs}
    degree = {}
    for _, a, b, _ in m.edges:
        degree.setdefault(a, set()).add(b)
    for junction in sorted(degree):
        if len(degree[junction]) < 3:
            continue
        for came_from in sorted(degree[junction]):
            if (junction, came_from) in have:
                continue
            dist = {n: m.distances_to(m.place_nodes(n))[junction] for n in names + symbols}
            listed = sorted(dist, key=lambda n: (dist[n], n))[:per_sign]
            m.sign(junction, came_from, names=[n for n in listed if n not in symbols],
                   symbols=[n for n in listed if n in symbols])


AREA_CATEGORIES = {"building", "wing", "area", "exit", "entrance", "lift", "elevator", "stairs",
                   "escalator", "taxi", "lobby", "car_park", "parking", "platform"}


def area_name_boards(m):
    """A "you are here" board at every area (a wing, an entrance, a lift lobby): its name,
    locational, facing each way in. Areas carry no door plate, so this board is how a
    robot without a floor plan confirms it has arrived (docs/FORMATS.md section 2)."""
    neighbours = {}
    for _, a, b, _ in m.edges:
        if m.nodes[a]["level"] == m.nodes[b]["level"]:
            neighbours.setdefault(a, set()).add(b)
            neighbours.setdefault(b, set()).add(a)
    # Where a junction board already faces that way in, it is the area's board (it lists
    # the area as here, or the real sign it copies does not): none is added in front of it.
    have = {(meta.get("_junction"), meta.get("_from")) for _, _, _, meta in m.signs}
    for nid in sorted(m.nodes):
        v = m.nodes[nid]
        if not v["name"] or v["meta"].get("category") not in AREA_CATEGORIES:
            continue
        for came_from in sorted(neighbours.get(nid, ())):
            if (nid, came_from) not in have:
                m.sign(nid, came_from, names=[v["name"]], offset=1.0)


def hospital(boards, readings):
    m = Map("hospital", "A general hospital with three towers (Ng Teng Fong-like). Boards at the main "
            "junctions copy real signs of the sign-understanding dataset.")
    # Route nodes. Entrance at the south, Tower A north, Towers B and C to the east.
    m.node(1, 0, 0, name="Main Entrance", aliases=["ENTRANCE"], category="exit")
    m.node(2, 0, 30)                     # J1: first junction
    m.node(3, 0, 45)                     # corridor node by the toilets
    m.node(4, 10, 45, name="Toilet", aliases=["TOILETS"], category="toilet")
    m.node(5, 0, 60, name="Tower A", aliases=["TOWER A(CLINICS)", "Tower A Lobby"], category="building")
    m.node(6, 0, 85, name="Clinics", aliases=["Specialist Outpatient Clinics"], category="room")
    m.node(7, 25, 60)                    # J3: junction on the way to Towers B and C
    m.node(8, 55, 60)                    # J4
    m.node(9, 85, 60, name="Tower B", aliases=["TOWER B(WARDS)", "Block B"], category="building")
    m.node(10, 85, 90, name="Tower C", aliases=["TOWER C(JCH)", "Jurong Community Hospital", "Community Hospital"], category="building")
    m.node(11, 115, 60)                  # J6
    m.node(12, 115, 35, name="Emergency", aliases=["A&E"], category="room")
    m.node(13, 115, 85, name="Wards", aliases=["Ward 21"], category="room")
    m.node(14, 140, 60, name="Discharge Pharmacy", aliases=["Pharmacy"], category="room")
    m.node(15, -30, 60)                  # west wing junction
    m.node(16, -30, 30, name="Radiology", category="room")
    m.node(17, 12, 72, name="Visitor Lift Lobby A", aliases=["VISITOR LIFTS"], category="lift")
    m.node(22, 0, 72)                    # corridor node by the visitor lifts
    m.node(18, -55, 60, name="Day Surgery", category="room")
    m.node(19, 55, 30, name="Kidney Unit", category="room")
    m.node(20, 85, 115, name="Rehabilitation Centre", category="room")
    m.node(21, 55, 90, name="Cafe", aliases=["CAFETERIA"], category="room")

    m.corridor(1, 2, 3, 5, 22, 6)
    m.corridor(22, 17)
    m.corridor(3, 4)
    m.corridor(2, 7)
    m.corridor(5, 7, 8, 9, 11, 14)
    m.corridor(9, 10, 20)
    m.corridor(11, 12)
    m.corridor(11, 13)
    m.corridor(5, 15, 18)
    m.corridor(15, 16)
    m.corridor(8, 19)
    m.corridor(8, 21)

    # Building blocks between the corridors: they hide boards from each other.
    block(m, 3, 3, 40, 27)
    block(m, 4, 48, 22, 57)
    block(m, 28, 63, 52, 87)
    block(m, 58, 63, 82, 87)
    block(m, 88, 63, 112, 82)
    block(m, 58, 33, 112, 57)
    block(m, -27, 33, -3, 57)
    block(m, -27, 63, -3, 87)

    def real(image, index):
        stem = image.rsplit(".", 1)[0]
        return (boards[(image, index)], {"dataset": "sign-understanding", "image": image, "object": index},
                readings.get(f"{stem}_{index}"))

    # Real boards, laid out so their arrows are true here.
    m.sign(2, 1, board=real("IMG_6416_frame_0013.jpg", 0))
    m.sign(2, 1, board=real("IMG_6416_frame_0013.jpg", 1), offset=2.5)
    m.sign(7, 2, board=real("IMG_6418_frame_0018.jpg", 0))
    m.sign(5, 3, board=real("IMG_6420_frame_0014.jpg", 0))
    m.sign(5, 15, board=real("IMG_6422_frame_0012.jpg", 0))
    m.sign(8, 7, board=real("IMG_6424_frame_0015.jpg", 1))
    m.sign(9, 8, board=real("IMG_6427_frame_0018.jpg", 0))
    # Generated boards for the other approaches.
    common = ["Tower A", "Tower B", "Tower C", "Emergency", "Clinics", "Main Entrance"]
    m.sign(2, 3, names=["Main Entrance", "Tower B", "Tower C", "Emergency"])
    m.sign(2, 7, names=["Main Entrance", "Tower A", "Radiology"], symbols=["Toilet"])
    m.sign(5, 6, names=["Tower B", "Main Entrance", "Radiology", "Day Surgery"], symbols=["Toilet"])
    m.sign(5, 7, names=["Clinics", "Radiology", "Main Entrance"], symbols=["Visitor Lift Lobby A"])
    m.sign(15, 18, names=["Tower A", "Tower B", "Radiology"], symbols=["Visitor Lift Lobby A"])
    m.sign(15, 16, names=["Tower A", "Tower B", "Day Surgery", "Clinics"])
    m.sign(15, 5, names=["Radiology", "Day Surgery"], symbols=["Visitor Lift Lobby A"])
    m.sign(7, 5, names=["Tower B", "Tower C", "Main Entrance", "Emergency"])
    m.sign(7, 8, names=["Tower A", "Main Entrance", "Clinics"])
    m.sign(8, 9, names=["Tower A", "Main Entrance", "Kidney Unit", "Cafe"])
    m.sign(8, 19, names=["Tower B", "Tower A", "Cafe", "Emergency"])
    m.sign(8, 21, names=["Tower B", "Tower A", "Kidney Unit", "Main Entrance"])
    m.sign(9, 11, names=["Tower C", "Tower A", "Main Entrance", "Cafe"])
    m.sign(9, 10, names=["Tower B", "Emergency", "Wards", "Main Entrance"])
    m.sign(11, 9, names=["Emergency", "Wards", "Discharge Pharmacy", "Tower C"])
    m.sign(11, 12, names=["Tower B", "Wards", "Discharge Pharmacy", "Tower C", "Main Entrance"])
    m.sign(11, 13, names=["Tower B", "Emergency", "Discharge Pharmacy", "Main Entrance"])
    m.sign(11, 14, names=["Tower B", "Emergency", "Wards", "Tower A"])
    m.sign(10, 9, names=["Rehabilitation Centre", "Tower B"])
    m.sign(10, 20, names=["Tower B", "Tower C", "Emergency"])
    m.sign(3, 2, names=["Tower A", "Clinics"], symbols=["Toilet"])
    m.sign(3, 5, names=["Main Entrance", "Tower B"], symbols=["Toilet"])
    complete_signage(m, ["Tower A", "Tower B", "Tower C", "Emergency", "Clinics", "Main Entrance", "Radiology",
                         "Day Surgery", "Wards", "Discharge Pharmacy", "Kidney Unit", "Cafe", "Rehabilitation Centre",
                         "Visitor Lift Lobby A"], ["Toilet"])
    return m


def mall(boards, readings):
    m = Map("mall", "A two-atrium shopping mall on one level: a ring of corridors around the atria, "
            "shops off the ring, entrances at both ends.")
    # Ring corridor around two atria, 120 m x 50 m.
    ring = [(1, 0, 0), (2, 40, 0), (3, 80, 0), (4, 120, 0), (5, 120, 50), (6, 80, 50), (7, 40, 50), (8, 0, 50)]
    for nid, x, y in ring:
        m.node(nid, x, y)
    m.corridor(1, 2, 3, 4, 5, 6, 7, 8, 1)
    m.node(9, 40, 25)   # bridge across the atria
    m.node(10, 80, 25)
    m.corridor(2, 9, 7)
    m.corridor(3, 10, 6)
    m.corridor(9, 10)
    shops = [
        (20, -20, 0, 1, "West Entrance", "exit"), (21, 140, 50, 5, "East Entrance", "exit"),
        (22, 40, -15, 2, "Supermarket", "room"), (23, 80, -15, 3, "Food Court", "room"),
        (24, 120, -15, 4, "Cinema", "room"), (25, 80, 65, 6, "Bookshop", "room"),
        (26, 40, 65, 7, "Pharmacy", "room"), (27, 0, 65, 8, "Toilets", "toilet"),
        (28, 60, 25, 9, "Information Counter", "room"), (29, 140, 0, 4, "Taxi Stand", "taxi"),
        (30, -20, 50, 8, "Car Park", "room"), (31, 100, 65, 6, "Electronics Store", "room"),
    ]
    for nid, x, y, via, name, cat in shops:
        m.node(nid, x, y, name=name, category=cat)
        m.corridor(via, nid)
    # Atria are voids with balustrades: they block sight across, bridges excepted.
    block(m, 3, 3, 37, 47)
    block(m, 43, 3, 77, 22)
    block(m, 43, 28, 77, 47)
    block(m, 83, 3, 117, 47)
    names = ["West Entrance", "East Entrance", "Supermarket", "Food Court", "Cinema", "Bookshop", "Pharmacy",
             "Information Counter", "Car Park", "Electronics Store"]
    symbols = ["Toilets", "Taxi Stand"]
    for junction in [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]:
        approaches = sorted({b for (_, a, b, _) in m.edges if a == junction})
        for came_from in approaches:
            # Six nearest destinations, as mall boards list.
            dist = {n: m.distances_to(m.place_nodes(n))[junction] for n in names + symbols}
            listed = sorted(dist, key=lambda n: (dist[n], n))[:6]
            m.sign(junction, came_from,
                   names=[n for n in listed if n not in symbols],
                   symbols=[n for n in listed if n in symbols])
    return m


def campus(boards, readings):
    m = Map("campus", "A university campus: two buildings of two levels each, joined by a covered walkway "
            "on level 0 and a link bridge on level 1; lifts and stairs between levels.")
    # Level 0
    m.node(1, 0, 0, name="Main Gate", category="exit", level=0)
    m.node(2, 0, 40, level=0)                   # plaza junction
    m.node(3, -40, 40, level=0)                 # building A ground lobby
    m.node(4, 40, 40, level=0)                  # building B ground lobby
    m.node(5, -40, 70, level=0, name="Lecture Theatre 1", category="room")
    m.node(6, -70, 40, level=0, name="Library", category="room")
    m.node(7, 40, 70, level=0, name="Canteen", aliases=["Food Court"], category="room")
    m.node(8, 70, 40, level=0, name="Sports Hall", category="room")
    m.node(9, -40, 20, level=0, name="Lift Lobby A", category="lift")
    m.node(10, 40, 20, level=0, name="Lift Lobby B", category="lift")
    m.node(11, 0, 70, level=0, name="Bus Stop", category="exit")
    # Level 1: lift landings above the lobbies, stairs landings a little off.
    m.node(21, -40, 20, level=1)                 # lift A, level 1
    m.node(22, 40, 20, level=1)                  # lift B, level 1
    m.node(23, -40, 40, level=1)                 # building A level 1 junction
    m.node(24, 40, 40, level=1)                  # building B level 1 junction
    m.node(25, -70, 40, level=1, name="Robotics Lab", aliases=["ROBOTICS LABORATORY"], category="room")
    m.node(26, -40, 70, level=1, name="Seminar Room 1-2", category="room")
    m.node(27, 70, 40, level=1, name="Dean's Office", category="room")
    m.node(28, 40, 70, level=1, name="Computer Lab", category="room")
    m.node(29, 0, 40, level=1)                   # link bridge middle
    m.node(30, -25, 55, level=0)                 # stairs foot, building A
    m.node(31, -25, 55, level=1)                 # stairs head, building A
    m.corridor(1, 2, 11)
    m.corridor(3, 2, 4)
    m.corridor(3, 5)
    m.corridor(3, 6)
    m.corridor(3, 9)
    m.corridor(4, 7)
    m.corridor(4, 8)
    m.corridor(4, 10)
    m.corridor(3, 30)
    m.corridor(9, 21, cost=15.0)    # lift A
    m.corridor(10, 22, cost=15.0)   # lift B
    m.corridor(30, 31, cost=12.0)   # stairs A
    m.corridor(21, 23, 25)
    m.corridor(23, 26)
    m.corridor(23, 31)
    m.corridor(22, 24, 27)
    m.corridor(24, 28)
    m.corridor(23, 29, 24)
    for level in (0, 1):
        block(m, -65, 45, -45, 65, level=level)
        block(m, 45, 45, 65, 65, level=level)
        block(m, -35, 3, -5, 35, level=level)
        block(m, 5, 3, 35, 35, level=level)
    ground = ["Main Gate", "Library", "Lecture Theatre 1", "Canteen", "Sports Hall", "Bus Stop"]
    upper = ["Robotics Lab", "Seminar Room 1-2", "Dean's Office", "Computer Lab"]
    m.sign(2, 1, names=["Library", "Canteen", "Sports Hall", "Lecture Theatre 1", "Bus Stop", "Robotics Lab", "Dean's Office"])
    m.sign(2, 3, names=["Main Gate", "Canteen", "Sports Hall", "Bus Stop", "Dean's Office"])
    m.sign(2, 4, names=["Main Gate", "Library", "Lecture Theatre 1", "Bus Stop", "Robotics Lab"])
    m.sign(2, 11, names=["Main Gate", "Library", "Canteen", "Sports Hall"])
    m.sign(3, 2, names=["Library", "Lecture Theatre 1", "Robotics Lab", "Seminar Room 1-2"], symbols=["Lift Lobby A"])
    m.sign(3, 6, names=["Main Gate", "Lecture Theatre 1", "Robotics Lab", "Canteen"], symbols=["Lift Lobby A"])
    m.sign(3, 5, names=["Main Gate", "Library", "Robotics Lab", "Seminar Room 1-2"])
    m.sign(3, 9, names=["Main Gate", "Library", "Lecture Theatre 1"])
    m.sign(4, 2, names=["Canteen", "Sports Hall", "Dean's Office", "Computer Lab"], symbols=["Lift Lobby B"])
    m.sign(4, 7, names=["Main Gate", "Sports Hall", "Dean's Office"], symbols=["Lift Lobby B"])
    m.sign(4, 8, names=["Main Gate", "Canteen", "Computer Lab", "Library"])
    m.sign(4, 10, names=["Main Gate", "Canteen", "Sports Hall"])
    m.sign(23, 21, names=["Robotics Lab", "Seminar Room 1-2", "Dean's Office", "Computer Lab"])
    m.sign(23, 25, names=["Seminar Room 1-2", "Dean's Office", "Computer Lab"], symbols=["Lift Lobby A"])
    m.sign(23, 26, names=["Robotics Lab", "Dean's Office", "Computer Lab"], symbols=["Lift Lobby A"])
    m.sign(23, 29, names=["Robotics Lab", "Seminar Room 1-2"], symbols=["Lift Lobby A"])
    m.sign(23, 31, names=["Robotics Lab", "Seminar Room 1-2", "Dean's Office"])
    m.sign(24, 22, names=["Dean's Office", "Computer Lab", "Robotics Lab"])
    m.sign(24, 27, names=["Computer Lab", "Robotics Lab", "Seminar Room 1-2"], symbols=["Lift Lobby B"])
    m.sign(24, 28, names=["Dean's Office", "Robotics Lab"], symbols=["Lift Lobby B"])
    m.sign(24, 29, names=["Dean's Office", "Computer Lab"], symbols=["Lift Lobby B"])
    return m


def main():
    boards, readings = load_real_boards()
    os.makedirs("maps", exist_ok=True)
    for build in (hospital, mall, campus):
        m = build(boards, readings)
        area_name_boards(m)
        path = os.path.join("maps", f"{m.name}.geojson")
        with open(path, "w") as f:
            json.dump(m.geojson(), f, indent=1)
            f.write("\n")
        print(f"{path}: {len(m.nodes)} nodes, {len(m.edges)} edges, {len(m.signs)} signs, {len(m.walls)} walls")


if __name__ == "__main__":
    sys.exit(main())
