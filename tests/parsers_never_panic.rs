//! Parsers and validators never panic, whatever the input.

use proptest::prelude::*;
use signnav::bt::parse_tree;
use signnav::cue::{place_name_similarity, Direction, Directions};
use signnav::floorplan::parse_floor_plan;
use signnav::replay::Recording;

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    let leaf = prop_oneof![
        Just(serde_json::Value::Null),
        any::<bool>().prop_map(serde_json::Value::from),
        any::<i64>().prop_map(serde_json::Value::from),
        (-1e6f64..1e6).prop_map(serde_json::Value::from),
        prop::sample::select(vec![
            "Feature",
            "Point",
            "LineString",
            "MultiLineString",
            "sign",
            "wall",
            "left",
            "x",
            "FeatureCollection"
        ])
        .prop_map(serde_json::Value::from),
    ];
    leaf.prop_recursive(5, 64, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(serde_json::Value::Array),
            prop::collection::btree_map(
                prop::sample::select(vec![
                    "type",
                    "features",
                    "properties",
                    "geometry",
                    "coordinates",
                    "id",
                    "startid",
                    "endid",
                    "metadata",
                    "kind",
                    "facing_deg",
                    "cues",
                    "place",
                    "label",
                    "dir",
                    "cost",
                    "name",
                    "level",
                    "size_m",
                    "reading"
                ])
                .prop_map(String::from),
                inner,
                0..6
            )
            .prop_map(|m| serde_json::Value::Object(m.into_iter().collect())),
        ]
    })
}

proptest! {
    #[test]
    fn floor_plan_parser_never_panics_on_text(text in ".{0,400}") {
        let _ = parse_floor_plan(&text, "fuzz");
    }

    #[test]
    fn floor_plan_parser_never_panics_on_geojson_shapes(features in prop::collection::vec(json_value(), 0..12)) {
        let text = serde_json::json!({"type": "FeatureCollection", "features": features}).to_string();
        if let Ok(plan) = parse_floor_plan(&text, "fuzz") {
            // Whatever loaded must be usable.
            let _ = signnav::floorplan::check::summarize(&plan);
        }
    }

    #[test]
    fn direction_and_cue_parsing_never_panic(label in ".{0,30}", list in prop::collection::vec(".{0,12}", 0..4)) {
        let _ = Direction::parse(&label);
        let _ = serde_json::from_value::<Directions>(serde_json::json!(list));
        let _ = place_name_similarity(&label, "Tower B");
    }

    #[test]
    fn tree_parser_never_panics(text in ".{0,300}", value in json_value()) {
        let _ = parse_tree(&text, "fuzz");
        let _ = parse_tree(&value.to_string(), "fuzz");
    }

    #[test]
    fn recording_reader_never_panics(lines in prop::collection::vec(".{0,120}", 0..5)) {
        let _ = Recording::read_from(lines.join("\n").as_bytes());
    }
}

fn generated_cues() -> impl Strategy<Value = Vec<signnav::cue::Cue>> {
    use signnav::cue::{Cue, Label, ALL_DIRECTIONS};
    let cue = (
        "[A-Z][A-Z0-9 /'&-]{0,14}[A-Z0-9]",
        prop::bool::ANY,
        prop::collection::btree_set(prop::sample::select(ALL_DIRECTIONS.to_vec()), 1..3),
    )
        .prop_map(|(place, symbol, dirs)| Cue {
            place,
            label: if symbol { Label::Symbol } else { Label::Text },
            dir: Directions(dirs.into_iter().collect()),
        });
    prop::collection::vec(cue, 1..6).prop_map(|mut cues| {
        // One cue per (label, place), as a dict answer can hold.
        let mut seen = std::collections::BTreeSet::new();
        cues.retain(|c| seen.insert((c.label, c.place.clone())));
        cues
    })
}

proptest! {
    #[test]
    fn vlm_answer_parser_never_panics(text in ".{0,300}") {
        let _ = signnav::perception::vlm::parse_answer(&text);
    }

    #[test]
    fn vlm_answer_parser_never_panics_on_near_answers(
        text in r#"[\[\]{}'":, A-Za-z`\n\\-]{0,200}"#
    ) {
        let parsed = signnav::perception::vlm::parse_answer(&text);
        prop_assert!(parsed.cues.iter().all(|c| !c.place.trim().is_empty() && !c.dir.0.is_empty()));
    }

    #[test]
    fn vlm_answers_round_trip_in_both_shapes(cues in generated_cues(), prose in "[a-z .]{0,30}") {
        use signnav::cue::Label;
        let mut want = cues.clone();
        want.sort();
        // The released Python-dict shape, in a code fence with prose around it.
        let dict = signnav::perception::vlm::replay_server::released_style_answer(&cues);
        let fenced = format!("{prose}\n```python\n{dict}\n```\n{prose}");
        // The JSON shape of our prompt, followed by prose.
        let group = |label: Label| -> serde_json::Map<String, serde_json::Value> {
            cues.iter().filter(|c| c.label == label)
                .map(|c| (c.place.clone(), serde_json::to_value(&c.dir).unwrap())).collect()
        };
        let json = serde_json::json!({"text": group(Label::Text), "symbol": group(Label::Symbol)});
        for text in [fenced, format!("{json} {prose}")] {
            let parsed = signnav::perception::vlm::parse_answer(&text);
            let mut got = parsed.cues.clone();
            got.sort();
            prop_assert_eq!(&got, &want, "{}", text);
            prop_assert!(parsed.errors.is_empty(), "{:?}", parsed.errors);
        }
    }
}

proptest! {
    #[test]
    fn vlm_box_parser_never_panics(
        text in r#"[\[\]{}'":, 0-9.a-z_\n-]{0,200}"#,
        w in 0u32..4000,
        h in 0u32..4000,
    ) {
        let text = format!("{{\"signs\": [{{\"box_2d\": {text}}}]}} {text}");
        if let Ok(boxes) = signnav::perception::detect::parse_vlm_boxes(&text, w, h) {
            for b in boxes {
                prop_assert!(b.bbox[0] < b.bbox[2] && b.bbox[1] < b.bbox[3]);
                prop_assert!(b.bbox.iter().all(|v| v.is_finite()));
            }
        }
    }
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0f64..100.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(0.0),
    ]
}

fn hostile_response() -> impl Strategy<Value = signnav::world::WorldResponse> {
    use signnav::geometry::Pose2;
    use signnav::world::*;
    let pose = (any_f64(), any_f64(), any_f64(), -3i64..3)
        .prop_map(|(x, y, h, l)| Pose2 {
            x_m: x,
            y_m: y,
            heading_rad: h,
            level: l,
        })
        .boxed();
    let opening = (0u64..6, prop::option::of(any_f64()), any_f64(), -2i64..3).prop_map(
        |(handle, bearing_deg, width_m, level_change)| Opening {
            handle,
            bearing_deg,
            width_m,
            level_change,
        },
    );
    let location = prop_oneof![
        Just(Location::Junction),
        (0u64..6, any_f64()).prop_map(|(opening, along_m)| Location::Corridor { opening, along_m }),
        Just(Location::OffRoute),
    ];
    let plane = (any_f64(), any_f64(), any_f64(), any_f64()).prop_map(|(x, y, nx, w)| SignPlane {
        centroid_m: [x, y, 2.0],
        normal: [nx, 1.0 - nx, 0.0],
        width_m: w,
        height_m: w,
    });
    let sighting =
        (0i64..5, any_f64(), any_f64(), plane).prop_map(|(track_id, d, a, plane)| SignSighting {
            track_id,
            distance_m: d,
            view_angle_deg: a,
            plane,
        });
    prop_oneof![
        (pose.clone(), location, prop::collection::vec(opening, 0..5)).prop_map(
            |(odometry, location, openings)| WorldResponse::Localized {
                odometry,
                location,
                openings
            }
        ),
        prop::collection::vec(sighting, 0..3).prop_map(|signs| WorldResponse::Sightings { signs }),
        prop::collection::vec(
            prop::sample::select(vec!["Tower B", "T0wer B", "", "Wards"]),
            0..3
        )
        .prop_map(|n| WorldResponse::PlacePlates {
            names: n.into_iter().map(String::from).collect()
        }),
        prop_oneof![
            Just(MotionStatus::Running),
            any_f64().prop_map(|used_s| MotionStatus::Done { used_s }),
            Just(MotionStatus::Blocked {
                reason: "no".into()
            }),
        ]
        .prop_map(|status| WorldResponse::Motion { status }),
        Just(WorldResponse::Stopped),
        (0i64..5).prop_map(|track_id| WorldResponse::Reading {
            result: Ok(SignReading {
                track_id,
                cues: vec![signnav::cue::Cue::text("TOWER B", Direction::Left)],
                errors: vec![],
            })
        }),
        prop::option::of(pose).prop_map(|pose| WorldResponse::GroundTruth {
            pose,
            travelled_m: None
        }),
        Just(WorldResponse::Unavailable {
            reason: "gone".into()
        }),
    ]
}

/// A world that answers in order from a list, whatever was asked.
struct Scripted(std::collections::VecDeque<signnav::world::WorldResponse>);

impl signnav::world::World for Scripted {
    fn handle(&mut self, _: &signnav::world::WorldRequest) -> signnav::world::WorldResponse {
        self.0
            .pop_front()
            .unwrap_or(signnav::world::WorldResponse::Unavailable {
                reason: "the script has ended".into(),
            })
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// A world answering nonsense (NaN poses, stale handles, wrong response kinds) never
    /// panics the mission, and the mission ends within its time limit.
    #[test]
    fn a_mission_survives_a_world_that_answers_nonsense(
        responses in prop::collection::vec(hostile_response(), 0..300),
        strategy in prop::sample::select(vec![
            signnav::mission::Strategy::Signs,
            signnav::mission::Strategy::Mapless,
            signnav::mission::Strategy::Explore,
            signnav::mission::Strategy::Oracle,
        ]),
    ) {
        use std::sync::Arc;
        let plan = Arc::new(
            parse_floor_plan(signnav::floorplan::DEFAULT_MAP_GEOJSON, "hospital").unwrap(),
        );
        let goal = signnav::mission::resolve_goal(&plan, "Tower B").unwrap();
        let start = signnav::mission::default_start(&plan, goal).unwrap();
        let mut config = signnav::mission::MissionConfig::new("Tower B", start);
        config.strategy = strategy;
        config.max_time_s = 20.0;
        let mission = signnav::mission::Mission::new(
            Arc::clone(&plan),
            Scripted(responses.into_iter().collect()),
            config,
        )
        .unwrap();
        let report = mission.run(&signnav::bt::default_tree()).report;
        prop_assert!(report.sim_time_s <= 20.0 + 1e-9);
        prop_assert!(report.ticks <= 201);
    }

    /// VLM settings from any TOML text are accepted or refused with a reason; accepted
    /// ones build a reader.
    #[test]
    fn vlm_configs_never_panic(
        text in "[a-z_ =\"0-9.\\-\n]{0,200}",
        timeout in any_f64(),
        cooldown in any_f64(),
        backoff in any_f64(),
    ) {
        let _ = toml::from_str::<signnav::perception::vlm::VlmConfig>(&text);
        let config = signnav::perception::vlm::VlmConfig {
            endpoint: Some("http://127.0.0.1:9/v1".into()),
            timeout_s: timeout,
            breaker_cooldown_s: cooldown,
            backoff_max_s: backoff,
            ..Default::default()
        };
        if config.validate().is_ok() {
            prop_assert!(signnav::perception::vlm::VlmReader::new(config).is_ok());
        }
    }

    /// Eval inputs of any shape are scored or reported as problems, never a panic.
    #[test]
    fn eval_inputs_never_panic(gt in json_value(), pred in json_value(), strict in any::<bool>()) {
        use signnav::eval::recognition::{load_ground_truth, load_predictions, score_recognition};
        let mut problems = Vec::new();
        let g = load_ground_truth(&gt, strict, &mut problems);
        let p = load_predictions(&pred, strict, &mut problems);
        let _ = score_recognition(&g, &p, &Default::default(), strict, problems);
        let _ = signnav::eval::calibrate::calibrate(&gt, &pred, &Default::default(), "x");
    }
}

/// Ranges as a driver may send them: any float, NaN, infinities, zeros.
fn laser_range() -> impl Strategy<Value = f32> {
    prop_oneof![
        0.0f32..30.0,
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(0.0f32),
        any::<f32>(),
    ]
}

proptest! {
    /// A laser scan from outside (`/scan`) never panics the corridor reader, and what it
    /// reads is finite: any ray count, increment, limits and ranges.
    #[test]
    fn the_scan_reader_never_panics_and_reads_finite_ways(
        ranges in prop::collection::vec(laser_range(), 0..800),
        angle_min in prop_oneof![-4.0f64..4.0, Just(f64::NAN)],
        increment in prop_oneof![-0.1f64..0.1, Just(0.0), Just(f64::NAN), Just(f64::INFINITY)],
        range_min in prop_oneof![-1.0f64..1.0, Just(f64::NAN)],
        range_max in prop_oneof![0.0f64..40.0, Just(f64::INFINITY), Just(f64::NAN)],
    ) {
        use signnav::perception::scan::{read_scan, Scan, ScanSettings};
        let scan = Scan {
            angle_min_rad: angle_min,
            angle_increment_rad: increment,
            range_min_m: range_min,
            range_max_m: range_max,
            ranges_m: &ranges,
        };
        let read = read_scan(&scan, &ScanSettings::default());
        for way in &read.openings {
            prop_assert!(way.bearing_deg.is_finite() && way.width_m.is_finite(), "{read:?}");
        }
    }
}

proptest! {
    /// Text boxes from any frame go into reading order without panicking (a comparator
    /// that was no total order once aborted a ROS mission on one frame), keeping every
    /// box, rows top to bottom and each row left to right.
    #[test]
    fn text_lines_go_into_reading_order_whatever_the_boxes(
        boxes in prop::collection::vec((0.0f32..640.0, 0.0f32..480.0, 1.0f32..200.0, 1.0f32..80.0), 0..60)
    ) {
        use signnav::perception::ocr::{sort_lines_in_reading_order, TextLine};
        let mut lines: Vec<TextLine> = boxes
            .iter()
            .map(|&(x, y, w, h)| TextLine {
                quad_px: [[x, y], [x + w, y], [x + w, y + h], [x, y + h]],
                box_score: 1.0,
                text: String::new(),
                confidence: 0.0,
            })
            .collect();
        sort_lines_in_reading_order(&mut lines);
        prop_assert_eq!(lines.len(), boxes.len());
        let tops: Vec<f32> = lines.iter().map(|l| (l.bounds_px()[1] + l.bounds_px()[3]) / 2.0).collect();
        // Rows never go back up by more than a line height.
        for pair in tops.windows(2) {
            prop_assert!(pair[1] >= pair[0] - 80.0, "{:?}", tops);
        }
    }
}

/// One OSM element written as XML from drawn parts: nodes near one spot (or anywhere),
/// ways over drawn node ids (some missing, some closed), multipolygons, tags from the
/// indoor vocabulary with drawn values (level strings included).
fn osm_xml() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "indoor",
        "highway",
        "door",
        "entrance",
        "level",
        "repeat_on",
        "ref",
        "name",
        "stairs",
        "building:part",
        "public_transport",
        "railway",
        "area",
        "shop",
        "amenity",
        "conveying",
        "incline",
        "type",
        "point:lowest",
    ]);
    let value = prop::sample::select(vec![
        "corridor",
        "room",
        "area",
        "pathway",
        "footway",
        "steps",
        "elevator",
        "yes",
        "no",
        "main",
        "platform",
        "multipolygon",
        "0",
        "1",
        "-1;0",
        "0-3",
        "-3--1",
        "1.5",
        "x",
        "0-1000",
        "",
        "toilets",
        "up",
        "down",
        "3078",
        "Hörsaal <1>",
    ]);
    let tags = prop::collection::vec((key, value), 0..6);
    let coordinate = prop_oneof![
        (51.0f64..51.001, 13.7f64..13.701),
        (-91.0f64..91.0, -181.0f64..181.0),
    ];
    let node = (0i64..40, coordinate, tags.clone());
    let closed = any::<bool>();
    let way = (
        40i64..60,
        prop::collection::vec(0i64..45, 0..12),
        closed,
        tags.clone(),
    );
    let relation = (
        60i64..64,
        prop::collection::vec((40i64..62, any::<bool>()), 0..5),
        tags,
    );
    (
        prop::collection::vec(node, 0..40),
        prop::collection::vec(way, 0..14),
        prop::collection::vec(relation, 0..3),
    )
        .prop_map(|(nodes, ways, relations)| {
            let tag_xml = |tags: &[(&str, &str)]| {
                tags.iter()
                    .map(|(k, v)| format!("<tag k='{k}' v='{}'/>", v.replace('<', "&lt;")))
                    .collect::<String>()
            };
            let mut xml = String::from("<?xml version='1.0'?><osm version='0.6'>");
            for (id, (lat, lon), tags) in &nodes {
                xml += &format!(
                    "<node id='{id}' lat='{lat}' lon='{lon}'>{}</node>",
                    tag_xml(tags)
                );
            }
            for (id, refs, closed, tags) in &ways {
                let mut refs = refs.clone();
                if *closed {
                    if let Some(&first) = refs.first() {
                        refs.push(first);
                    }
                }
                let nds: String = refs.iter().map(|r| format!("<nd ref='{r}'/>")).collect();
                xml += &format!("<way id='{id}'>{nds}{}</way>", tag_xml(tags));
            }
            for (id, members, tags) in &relations {
                let m: String = members
                    .iter()
                    .map(|(r, outer)| {
                        format!(
                            "<member type='way' ref='{r}' role='{}'/>",
                            if *outer { "outer" } else { "inner" }
                        )
                    })
                    .collect();
                xml += &format!("<relation id='{id}'>{m}{}</relation>", tag_xml(tags));
            }
            xml + "</osm>"
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// The OSM importer returns a plan or an error on any element soup, and whatever plan
    /// it returns loads (it is checked by the ordinary loader inside).
    #[test]
    fn the_osm_importer_never_panics(xml in osm_xml()) {
        let limits = signnav::osm::read::ReadLimits::default();
        let read = signnav::osm::read::read_xml(xml.as_bytes(), &limits, &mut |_| {});
        if let Ok(data) = read {
            let _ = signnav::osm::import_data(&data, "drawn");
        }
    }

    /// Bytes that are no XML at all, or XML cut anywhere.
    #[test]
    fn the_osm_reader_never_panics_on_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400), cut in 0usize..2000) {
        let limits = signnav::osm::read::ReadLimits::default();
        let _ = signnav::osm::read::read_xml(bytes.as_slice(), &limits, &mut |_| {});
        let osm = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/osm/darmstadt_hbf.osm")).unwrap_or_default();
        let cut = osm.char_indices().map(|(i, _)| i).nth(cut * 500).unwrap_or(osm.len());
        let _ = signnav::osm::read::read_xml(&osm.as_bytes()[..cut], &limits, &mut |_| {});
    }
}
