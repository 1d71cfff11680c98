//! `status` reports the link's reply latency beyond the wire, and warns when it would make the
//! streamed mode's cycles late: a served robot answering at once, then one behind a link that
//! delays every byte (as an FTDI adapter at its default 16 ms latency timer does).

mod common;

use common::{Scratch, serve_with};

fn latency(s: &Scratch, link: &std::path::Path) -> serde_json::Value {
    s.json(&["--port", link.to_str().unwrap(), "status"])
}

#[test]
fn status_reports_the_link_latency_and_warns_when_it_is_high() {
    let s = Scratch::new("status-latency");
    let link = s.0.join("bus");
    let quick = serve_with(&s, &link, &[], None);
    let doc = latency(&s, &link);
    let ms = doc["link_latency_ms"]
        .as_f64()
        .expect("the latency measured");
    // The emulated boards answer within their servo tick; a pseudo-terminal adds little.
    assert!((0.0..5.0).contains(&ms), "{ms} ms");
    assert!(doc["link_latency_warning"].is_null(), "{doc}");
    drop(quick);
    let _ = std::fs::remove_file(&link);

    let _slow = serve_with(&s, &link, &["--sim-fault", "delay=16"], None);
    let doc = latency(&s, &link);
    let ms = doc["link_latency_ms"].as_f64().unwrap();
    assert!(ms > 3.4, "{ms} ms behind a delaying link");
    let warning = doc["link_latency_warning"].as_str().expect("a warning");
    assert!(warning.contains("latency timer to 1 ms"), "{warning}");
}

/// `sim serve` holds its replies back by `delay=` and `jitter=` only; the faults that act on
/// the in-process device are refused there, before anything is served.
#[test]
fn sim_serve_takes_only_the_adapters_latency_faults() {
    let s = Scratch::new("serve-faults");
    for fault in ["corrupt=0.01", "cable@1", "monitor=0.5"] {
        let out = s.run(&["--sim-fault", fault, "sim", "serve"]);
        common::refused(
            &out,
            "sim serve takes --sim-fault delay=MS, jitter=MS and seed=N only",
        );
    }
}
