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
