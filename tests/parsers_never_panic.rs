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
