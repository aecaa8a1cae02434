//! A page's side of the live view for `bench --view`: the WebSocket handshake (RFC 6455)
//! and a thread that reads every update the server sends, as a browser would, without
//! drawing it (a browser's own CPU is not the SITL's).

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// A connected page; it disconnects when dropped.
pub struct Page {
    stream: TcpStream,
    received: Arc<AtomicU64>,
    reader: Option<std::thread::JoinHandle<()>>,
}

impl Page {
    /// Opens the view's WebSocket at `addr` and starts reading it.
    pub fn connect(addr: SocketAddr) -> Result<Page, String> {
        let fail = |e: std::io::Error| format!("the bench's page on {addr}: {e}");
        let mut stream = TcpStream::connect_timeout(&addr, Duration::from_secs(5)).map_err(fail)?;
        stream
            .set_read_timeout(Some(Duration::from_secs(5)))
            .map_err(fail)?;
        // Any 16 bytes in base64 are a valid key; the server's answer is not checked
        // beyond its status: this page only reads.
        write!(
            stream,
            "GET /ws HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: cXVhZHNpdGwgYmVuY2ggcGFnZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        .map_err(fail)?;
        let mut head = Vec::new();
        let mut byte = [0u8; 1];
        while !head.ends_with(b"\r\n\r\n") {
            stream.read_exact(&mut byte).map_err(fail)?;
            head.push(byte[0]);
        }
        if !head.starts_with(b"HTTP/1.1 101") {
            return Err(format!(
                "the bench's page on {addr}: no WebSocket: {}",
                String::from_utf8_lossy(&head).lines().next().unwrap_or("")
            ));
        }
        stream.set_read_timeout(None).map_err(fail)?;
        let received = Arc::new(AtomicU64::new(0));
        let mut reading = stream.try_clone().map_err(fail)?;
        let counter = received.clone();
        let reader = std::thread::Builder::new()
            .name("bench-page".into())
            .spawn(move || {
                let mut buf = vec![0u8; 64 * 1024];
                while let Ok(n @ 1..) = reading.read(&mut buf) {
                    counter.fetch_add(n as u64, Ordering::Relaxed);
                }
            })
            .map_err(fail)?;
        Ok(Page {
            stream,
            received,
            reader: Some(reader),
        })
    }

    /// Bytes the server has sent the page so far.
    pub fn received_bytes(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }
}

impl Drop for Page {
    fn drop(&mut self) {
        let _ = self.stream.shutdown(Shutdown::Both);
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
    }
}
