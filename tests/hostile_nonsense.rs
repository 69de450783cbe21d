//! Nonsense a careless user gives, refused or said, never read as something else: a floor
//! plan's wrong types, a plan on which nothing can be benchmarked, ground truth with labels
//! that are none, two images of one name. (Issue "Hostile inputs, round 3".)

mod common;

use common::{root, signnav};

/// Nonsense in a floor plan or a scores' input is refused or said, never read as
/// something else: each case exits as expected and says what is wrong.
#[test]
fn nonsense_is_refused_or_said_not_read_as_something_else() {
    let dir = tempfile::tempdir().unwrap();
    let node = |id: i64, meta: serde_json::Value| {
        serde_json::json!({"type": "Feature", "properties": {"id": id, "metadata": meta},
            "geometry": {"type": "Point", "coordinates": [id as f64 * 10.0, 0.0]}})
    };
    let edge = |id: i64, a: i64, b: i64, extra: serde_json::Value| {
        let mut props = serde_json::json!({"id": id, "startid": a, "endid": b});
        props
            .as_object_mut()
            .unwrap()
            .extend(extra.as_object().unwrap().clone());
        serde_json::json!({"type": "Feature", "properties": props,
            "geometry": {"type": "LineString", "coordinates": []}})
    };
    let plan = |features: Vec<serde_json::Value>| {
        serde_json::json!({"type": "FeatureCollection", "features": features}).to_string()
    };
    let named = |extra: serde_json::Value| {
        vec![
            node(1, serde_json::json!({"name": "A"})),
            node(2, serde_json::json!({"name": "B"})),
            edge(3, 1, 2, extra.clone()),
            edge(4, 2, 1, extra),
        ]
    };
    let cases: Vec<(&str, String, i32, &str)> = vec![
        ("empty", plan(vec![]), 2, "cannot go anywhere"),
        (
            "one node",
            plan(vec![node(1, serde_json::json!({"name": "A"}))]),
            2,
            "cannot go anywhere",
        ),
        (
            "no place",
            plan(vec![
                node(1, serde_json::json!({})),
                node(2, serde_json::json!({})),
                edge(3, 1, 2, serde_json::json!({})),
            ]),
            0,
            "no named place",
        ),
        (
            "half a level",
            plan(vec![
                node(1, serde_json::json!({"name": "A", "level": 0.5})),
                node(2, serde_json::json!({"name": "B"})),
            ]),
            2,
            "metadata.level",
        ),
        (
            "a numeric name",
            plan(vec![node(1, serde_json::json!({"name": 123}))]),
            2,
            "metadata.name",
        ),
        (
            "aliases as a string",
            plan(vec![node(
                1,
                serde_json::json!({"name": "A", "aliases": "Hall"}),
            )]),
            2,
            "metadata.aliases",
        ),
        (
            "an endless cost",
            plan(named(serde_json::json!({"cost": 1e308}))),
            2,
            "`cost`",
        ),
        (
            "a self-loop",
            plan(
                [
                    named(serde_json::json!({})),
                    vec![edge(5, 1, 1, serde_json::json!({}))],
                ]
                .concat(),
            ),
            0,
            "to itself goes nowhere",
        ),
        (
            "an empty name",
            plan(
                [
                    named(serde_json::json!({})),
                    vec![node(6, serde_json::json!({"name": " "}))],
                ]
                .concat(),
            ),
            0,
            "is no place",
        ),
    ];
    for (what, text, code, said) in cases {
        let path = dir.path().join("plan.geojson");
        std::fs::write(&path, &text).unwrap();
        let out = signnav(&["map", "check", path.to_str().unwrap()]);
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert_eq!(out.status.code(), Some(code), "{what}: {all}");
        assert!(all.contains(said), "{what}: {all}");
    }
    // bench on a plan where no episode can be drawn: refused, not a row of NaN.
    let maps = dir.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    std::fs::write(
        maps.join("noplace.geojson"),
        plan(vec![
            node(1, serde_json::json!({})),
            node(2, serde_json::json!({})),
            edge(3, 1, 2, serde_json::json!({})),
        ]),
    )
    .unwrap();
    let out = signnav(&[
        "-q",
        "bench",
        "--maps",
        maps.to_str().unwrap(),
        "--episodes",
        "3",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no episode can be drawn"), "{stderr}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("NaN"));
    // A ground-truth direction that is no label is an input problem, counted.
    let gt: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fixtures/sign-understanding/gt_annotation.json"))
            .unwrap(),
    )
    .unwrap();
    let mut gt = gt;
    let labels = gt[0]["annotation"][0]["text labels"]
        .as_object_mut()
        .unwrap();
    let first = labels.keys().next().unwrap().clone();
    labels.insert(first, serde_json::json!("sideways"));
    let gt_path = dir.path().join("gt.json");
    std::fs::write(&gt_path, gt.to_string()).unwrap();
    let out = signnav(&[
        "eval",
        "recognition",
        "--gt",
        gt_path.to_str().unwrap(),
        "--pred",
        "fixtures/sign-understanding/gemini-2.0-flash_recognition.json",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let scores = String::from_utf8_lossy(&out.stdout);
    assert!(
        scores.contains("sideways") && scores.contains("is no direction label"),
        "{scores}"
    );
}

/// Two images of one file name would keep one reading: refused.
#[cfg(feature = "onnx")]
#[test]
fn two_images_of_one_name_are_refused_by_read() {
    let dir = tempfile::tempdir().unwrap();
    for (sub, ext) in [("a", "jpg"), ("b", "png")] {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        std::fs::copy(
            root().join("fixtures/real_signs/crops/umn_b_0320_0.jpg"),
            dir.path().join(sub).join(format!("x.{ext}")),
        )
        .unwrap();
    }
    let a = dir.path().join("a/x.jpg");
    let b = dir.path().join("b/x.png");
    let out = signnav(&["read", a.to_str().unwrap(), b.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("both read as \"x\""), "{stderr}");
}
