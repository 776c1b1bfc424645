//! A fault-injecting TCP proxy for the fleet's tests: forwards every connection to a target, delaying
//! the bytes of both directions by a set time; a blackout cuts every connection and refuses new ones
//! until it ends (a radio link gone: the peers notice by their leases, then connect again).

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub struct Proxy {
    pub addr: SocketAddr,
    shared: Arc<Shared>,
}

struct Shared {
    target: SocketAddr,
    delay_ms: AtomicU64,
    blackout: AtomicBool,
    /// Bumped by every blackout: connections of an older epoch end.
    epoch: AtomicU64,
    streams: Mutex<Vec<TcpStream>>,
}

impl Proxy {
    pub fn start(target: SocketAddr) -> Proxy {
        let listener = TcpListener::bind("127.0.0.1:0").expect("proxy port");
        let addr = listener.local_addr().expect("proxy address");
        let shared = Arc::new(Shared {
            target,
            delay_ms: AtomicU64::new(0),
            blackout: AtomicBool::new(false),
            epoch: AtomicU64::new(0),
            streams: Mutex::new(Vec::new()),
        });
        let s = shared.clone();
        std::thread::spawn(move || {
            for conn in listener.incoming() {
                let Ok(client) = conn else { continue };
                if s.blackout.load(Ordering::SeqCst) {
                    let _ = client.shutdown(std::net::Shutdown::Both);
                    continue;
                }
                let Ok(server) = TcpStream::connect(s.target) else { continue };
                let _ = client.set_nodelay(true);
                let _ = server.set_nodelay(true);
                let epoch = s.epoch.load(Ordering::SeqCst);
                {
                    let mut streams = s.streams.lock().expect("proxy lock");
                    streams.push(client.try_clone().expect("clone"));
                    streams.push(server.try_clone().expect("clone"));
                }
                pipe(s.clone(), client.try_clone().expect("clone"), server.try_clone().expect("clone"), epoch);
                pipe(s.clone(), server, client, epoch);
            }
        });
        Proxy { addr, shared }
    }

    /// Every byte waits this long before it is passed on, both ways.
    pub fn set_delay(&self, delay: Duration) {
        self.shared.delay_ms.store(delay.as_millis() as u64, Ordering::SeqCst);
    }

    /// Cuts every connection; new ones are refused until [`Proxy::end_blackout`].
    pub fn start_blackout(&self) {
        self.shared.blackout.store(true, Ordering::SeqCst);
        self.shared.epoch.fetch_add(1, Ordering::SeqCst);
        for s in self.shared.streams.lock().expect("proxy lock").drain(..) {
            let _ = s.shutdown(std::net::Shutdown::Both);
        }
    }

    pub fn end_blackout(&self) {
        self.shared.blackout.store(false, Ordering::SeqCst);
    }
}

/// One direction: a reader thread stamps each chunk, a writer thread passes it on once its delay is over.
fn pipe(shared: Arc<Shared>, mut from: TcpStream, mut to: TcpStream, epoch: u64) {
    let (tx, rx) = mpsc::channel::<(Instant, Vec<u8>)>();
    let s = shared.clone();
    std::thread::spawn(move || {
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            match from.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    let due = Instant::now() + Duration::from_millis(s.delay_ms.load(Ordering::SeqCst));
                    if tx.send((due, buf[..n].to_vec())).is_err() {
                        break;
                    }
                }
            }
        }
    });
    std::thread::spawn(move || {
        while let Ok((due, bytes)) = rx.recv() {
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            if shared.epoch.load(Ordering::SeqCst) != epoch || to.write_all(&bytes).is_err() {
                break;
            }
        }
        let _ = to.shutdown(std::net::Shutdown::Both);
    });
}
