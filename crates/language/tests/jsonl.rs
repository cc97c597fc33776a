//! The JSON Lines tool: output in input order, bad lines reported by line number and skipped,
//! failing texts isolated from the rest of their batch.

use ilc_language::{Embedder, JsonlSummary, LanguageError, LineError, embed_jsonl};

/// Embeds a text as `[len, 1]` and refuses texts containing "boom".
struct Stub;

impl Embedder for Stub {
    fn dim(&self) -> usize {
        2
    }

    fn model_id(&self) -> &str {
        "stub"
    }

    fn embed(&self, text: &str) -> Result<Vec<f32>, LanguageError> {
        if text.contains("boom") {
            return Err(LanguageError::InvalidOption {
                option: "text",
                value: text.to_owned(),
                expected: "no boom".to_owned(),
            });
        }
        Ok(vec![text.len() as f32, 1.0])
    }

    fn embed_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, LanguageError> {
        texts.iter().map(|text| self.embed(text)).collect()
    }
}

#[derive(serde::Deserialize)]
struct Out {
    text: String,
    embedding: Vec<f32>,
}

#[test]
fn bad_lines_are_reported_and_skipped() {
    let mut input = Vec::new();
    input.extend_from_slice(b"{\"text\": \"walk forward\"}\n");
    input.extend_from_slice(b"not json\n");
    input.extend_from_slice(b"\n");
    input.extend_from_slice(b"{\"txt\": \"stop\"}\n");
    input.extend_from_slice(b"{\"text\": 3}\n");
    input.extend_from_slice(b"{\"text\": \"\xff\xfe\"}\n");
    input.extend_from_slice(b"{\"text\": \"boom\", \"id\": 7}\n");
    input.extend_from_slice("{\"text\": \"向前走\"}\n".as_bytes());
    input.extend_from_slice(b"{\"text\": \"\"}"); // no final newline

    for batch in [1, 2, 100] {
        let mut output = Vec::new();
        let mut errors: Vec<LineError> = Vec::new();
        let summary = embed_jsonl(&input[..], &mut output, &Stub, batch, &mut |e| {
            errors.push(e.clone())
        })
        .unwrap();
        assert_eq!(
            summary,
            JsonlSummary {
                embedded: 3,
                skipped: 5
            }
        );
        let mut lines: Vec<usize> = errors.iter().map(|e| e.line).collect();
        lines.sort_unstable();
        assert_eq!(lines, [2, 4, 5, 6, 7], "batch {batch}: {errors:?}");
        let out: Vec<Out> = String::from_utf8(output)
            .unwrap()
            .lines()
            .map(|line| serde_json::from_str(line).unwrap())
            .collect();
        let texts: Vec<&str> = out.iter().map(|o| o.text.as_str()).collect();
        assert_eq!(texts, ["walk forward", "向前走", ""]);
        assert_eq!(out[1].embedding, [9.0, 1.0]);
    }
}

#[test]
fn a_zero_batch_is_refused() {
    let result = embed_jsonl(&b""[..], &mut Vec::new(), &Stub, 0, &mut |_| {});
    assert!(matches!(result, Err(LanguageError::InvalidOption { .. })));
}
