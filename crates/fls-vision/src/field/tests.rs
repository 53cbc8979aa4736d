use super::*;

/// The innomaker camera's focal length, pixels.
const FX: f64 = 670.11356945;

/// The shipped 3 × 1 m map.
pub(crate) fn field_map_json() -> String {
    include_str!("../../../../docs/examples/marker-map-3x1.json").to_string()
}

#[test]
fn the_field_map_parses_and_its_markers_are_told_apart() {
    let map = MarkerMap::from_json_str(&field_map_json(), "field.json").unwrap();
    assert_eq!(map.markers().len(), 10);
    assert_eq!(map.markers()[2].id, "R2");
    let (d, a, b) = map.closest_pair().unwrap();
    // docs/examples/make_marker_maps.py keeps ≥ 6 mm RMS per LED between any two of a size (and
    // against any relabelling); the file's coordinates are rounded to 0.1 mm.
    assert!(d > 0.0059 && d < 0.03, "{d} {a} {b}");
    map.check_distinct(FX, 2.0, 1.0).unwrap();
    // Asked for more than the layouts give, the closest pair is named.
    let e = map.check_distinct(FX, 2.0, 5.0).unwrap_err().to_string();
    assert!(e.contains(&format!("{a:?}")) && e.contains(&format!("{b:?}")) && e.contains("px"), "{e}");
}

#[test]
fn a_scaled_copy_or_a_square_cannot_be_told_apart() {
    let copy = r#"{"format": "fls-marker-map", "version": 1, "markers": [
        {"id": "one", "points_m": [[0.004, 0.036, 0], [-0.042, 0.004, 0], [0.004, -0.034, 0], [0.034, -0.007, 0]]},
        {"id": "two", "points_m": [[1.006, 0.054, 0], [0.937, 0.006, 0], [1.006, -0.051, 0], [1.051, -0.0105, 0]]}]}"#;
    let map = MarkerMap::from_json_str(copy, "copy.json").unwrap();
    let e = map.check_distinct(FX, 2.0, 1.0).unwrap_err();
    assert!(e.is_bad_input());
    let e = e.to_string();
    assert!(e.contains("\"one\"") && e.contains("\"two\"") && e.contains("copy.json"), "{e}");
    let square = MarkerMap::single(&[
        Point3::new(-0.02, -0.02, 0.0),
        Point3::new(0.02, -0.02, 0.0),
        Point3::new(0.02, 0.02, 0.0),
        Point3::new(-0.02, 0.02, 0.0),
    ])
    .unwrap();
    let e = square.check_distinct(FX, 2.0, 1.0).unwrap_err().to_string();
    assert!(e.contains("symmetric"), "{e}");
}

#[test]
fn bad_maps_name_the_field_and_the_value() {
    let ok = field_map_json();
    let cases: Vec<(String, &str)> = vec![
        ("[]".into(), "<document>"),
        ("{".into(), "not JSON"),
        (ok.replace("fls-marker-map", "fls-map"), "format"),
        (ok.replace("\"version\": 1", "\"version\": 2"), "version"),
        (ok.replace("\"id\": \"R1\"", "\"id\": \"R0\""), "markers[1].id"),
        (ok.replace("\"id\": \"R1\"", "\"id\": \"\""), "markers[1].id"),
        (ok.replace("\"version\": 1", "\"version\": 1, \"colour\": 3"), "colour"),
        (r#"{"format": "fls-marker-map", "version": 1, "markers": []}"#.into(), "markers"),
        (
            r#"{"format": "fls-marker-map", "version": 1, "markers": [{"id": "x", "points_m": [[0,0,0],[1,0,0],[1,1,0]]}]}"#
                .into(),
            "3 LEDs",
        ),
        (
            r#"{"format": "fls-marker-map", "version": 1, "markers": [{"id": "x", "points_m": [[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#
                .into(),
            "one line",
        ),
        (
            r#"{"format": "fls-marker-map", "version": 1, "markers": [{"id": "x", "points_m": [[0,0,0],[1,0,0.1],[1,1,0],[0,1,0]]}]}"#
                .into(),
            "markers[0].points_m[1][2]",
        ),
        (
            r#"{"format": "fls-marker-map", "version": 1, "markers": [{"id": "x", "points_m": [[0,0,0],[1e300,0,0],[1,1,0],[0,1,0]]}]}"#
                .into(),
            "markers[0].points_m[1][0]",
        ),
        (
            r#"{"format": "fls-marker-map", "version": 1, "markers": [{"id": "x", "points_m": [[0,0,0],"a",[1,1,0],[0,1,0]]}]}"#
                .into(),
            "markers[0].points_m[1]",
        ),
    ];
    for (text, want) in cases {
        let e = MarkerMap::from_json_str(&text, "m.json").unwrap_err();
        assert!(e.is_bad_input());
        let e = e.to_string();
        assert!(e.contains(want) && e.contains("m.json"), "{want}: {e}");
    }
}

#[test]
fn leds_listed_in_another_order_are_sorted_by_angle() {
    let text = r#"{"format": "fls-marker-map", "version": 1, "markers": [
        {"id": "x", "points_m": [[0.03, 0.0, 0], [-0.03, 0.0, 0], [0.0, 0.04, 0], [0.0, -0.02, 0]]}]}"#;
    let map = MarkerMap::from_json_str(text, "m.json").unwrap();
    let xy: Vec<_> = map.markers()[0].points_m.iter().map(|p| (p.x, p.y)).collect();
    // About the centroid (0, 0.005), atan2 ascending: (−0.03, 0) at −170°, (0, −0.02) −90°,
    // (0.03, 0) −9°, (0, 0.04) 90°.
    assert_eq!(xy, vec![(-0.03, 0.0), (0.0, -0.02), (0.03, 0.0), (0.0, 0.04)]);
}

#[test]
fn the_similarity_fit_is_exact_for_a_turned_scaled_copy() {
    let p = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(0.3, 0.8), Vector2::new(-0.2, 0.5)];
    let (s, c) = 0.7f64.sin_cos();
    let q: Vec<_> = p
        .iter()
        .map(|v| 2.5 * Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y) + Vector2::new(3.0, -1.0))
        .collect();
    let (scale, rms) = similarity_fit(&p, &q).unwrap();
    assert!((scale - 2.5).abs() < 1e-12 && rms < 1e-12, "{scale} {rms}");
    // A mirror image is not a similarity.
    let m: Vec<_> = p.iter().map(|v| Vector2::new(-v.x, v.y)).collect();
    assert!(similarity_fit(&p, &m).unwrap().1 > 0.1);
}
