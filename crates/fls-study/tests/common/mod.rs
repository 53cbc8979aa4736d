//! Helpers shared by the integration tests: an in-process server on a free port.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::net::SocketAddr;
use std::path::Path;

/// The admin token the test servers use.
pub const TOKEN: &str = "test-admin-token";

/// Starts `fls_study::server::serve` on 127.0.0.1 (free port) in a background thread; returns its
/// base URL. The server lives until the test process ends.
pub fn start_server(db: &Path) -> String {
    let (tx, rx) = std::sync::mpsc::channel::<SocketAddr>();
    let db = db.to_path_buf();
    std::thread::spawn(move || {
        let listen: SocketAddr = "127.0.0.1:0".parse().unwrap();
        fls_study::server::serve(&db, listen, TOKEN, move |addr| {
            tx.send(addr).unwrap();
        })
        .unwrap();
    });
    let addr = rx.recv_timeout(std::time::Duration::from_secs(30)).expect("server started");
    format!("http://{addr}")
}

/// A blocking HTTP client with a short timeout.
pub fn client() -> reqwest::blocking::Client {
    reqwest::blocking::Client::builder().timeout(std::time::Duration::from_secs(10)).build().unwrap()
}
