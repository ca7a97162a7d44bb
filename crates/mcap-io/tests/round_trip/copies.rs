//! The input channels copied into the output with their schemas, encodings and metadata.

use super::*;

#[test]
fn copies_keep_each_channel_its_schema_encoding_and_metadata() {
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("channels.mcap");
    let mut w = LogWriter::create(&input).unwrap();
    let meta: std::collections::BTreeMap<String, String> =
        [("frame".to_string(), "front".to_string())].into();
    let a = w
        .add_channel(
            "/camera",
            Some(&SchemaSpec::json("x.A", r#"{"title": "A"}"#)),
            "json",
            &Default::default(),
        )
        .unwrap();
    let b = w
        .add_channel(
            "/camera",
            Some(&SchemaSpec::json("x.B", r#"{"title": "B"}"#)),
            "json",
            &meta,
        )
        .unwrap();
    let raw = w
        .add_channel("/raw", None, "cbor", &Default::default())
        .unwrap();
    for k in 0..3u64 {
        w.write_to_channel(a, 10 * k, 10 * k, b"\"x.A\"").unwrap();
        w.write_to_channel(b, 10 * k + 1, 10 * k + 1, b"\"x.B\"")
            .unwrap();
        w.write_to_channel(raw, 10 * k + 2, 10 * k + 2, b"\xa0")
            .unwrap();
    }
    w.finish().unwrap();
    let out = tmp.path().join("out.mcap");
    let (_, maps) = fixtures();
    let r = predict_log(&input, &model(), &maps, &out, |_, _| {}, |_| {}).unwrap();
    assert_eq!(r.messages, 9);
    let bytes = std::fs::read(&out).unwrap();
    let mut seen = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let c = &m.channel;
        match c.topic.as_str() {
            "/camera" => {
                let schema = c.schema.as_ref().unwrap();
                assert_eq!(m.data.as_ref(), format!("{:?}", schema.name).as_bytes());
                assert_eq!(
                    (schema.encoding.as_str(), c.message_encoding.as_str()),
                    ("jsonschema", "json")
                );
                let want_meta = if schema.name == "x.B" {
                    meta.clone()
                } else {
                    Default::default()
                };
                assert_eq!(c.metadata, want_meta);
            }
            "/raw" => {
                assert!(c.schema.is_none(), "no schema, as in the input");
                assert_eq!(
                    (c.message_encoding.as_str(), m.data.as_ref()),
                    ("cbor", &b"\xa0"[..])
                );
            }
            other => panic!("{other}"),
        }
        seen += 1;
    }
    assert_eq!(seen, 9);
}
