//! The virtual arm on the wire: one thread that runs the firmware's 1 kHz period on the wall clock
//! and, between periods, serves UDP datagrams and a serial stream.
//!
//! One thread, no locks in the loop's path (the status and trace are copied out under a mutex once
//! per period): packets are handled in arrival order between physics periods, as a single-core
//! firmware would. Replies go back to the datagram's sender (any number of clients), one packet per
//! datagram (pybravo decodes a datagram as one packet); heartbeats go to every client that has sent
//! something (the most recent [`MAX_CLIENTS`]) and to the serial line.
//!
//! Pacing: period `k` is due at `start + k · 1 ms`; between looks at the sockets the loop naps
//! (at most [`NAP`]) until then. A
//! period that starts more than one period after its due time counts as late; if the loop falls
//! more than [`RESYNC_AFTER`] behind (a stalled machine), it starts the schedule afresh and counts
//! a resync instead of racing to catch up.
//!
//! With a state file ([`ServerOptions::state`], see `state.rs`) the obstacles it holds are loaded
//! before the loop starts, and the file is rewritten (atomically) after each packet batch that set
//! an obstacle.

use std::io::{ErrorKind, Read, Write};

use serialport::SerialPort;
use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use bravo7_core::model::Model;
use bravo7_reach::{FrameReader, Packet, MAX_FRAME};

use crate::firmware::{Counters, Firmware, FirmwareOptions, Obstacles, PERIOD};
use crate::state;

/// Clients remembered for heartbeats.
pub const MAX_CLIENTS: usize = 16;

/// How far behind the schedule the loop may fall before it starts afresh.
pub const RESYNC_AFTER: Duration = Duration::from_millis(100);

/// The longest nap between looks at the sockets while waiting for a period: bounds the added
/// reply latency.
pub const NAP: Duration = Duration::from_micros(50);

/// Where the virtual arm listens.
#[derive(Debug, Clone, Default)]
pub struct ServerOptions {
    /// UDP address to bind (port 0: a free port).
    pub udp: Option<SocketAddr>,
    /// Serial line.
    pub serial: Option<Serial>,
    /// Periods kept in the trace (0: none).
    pub trace_capacity: usize,
    /// The state file (`state.rs`): the obstacles are loaded from it at start (none if it does not
    /// exist yet) and written to it whenever one is set. None: nothing is kept across a restart.
    pub state: Option<PathBuf>,
}

/// A serial line for the virtual arm.
#[derive(Debug, Clone)]
pub enum Serial {
    /// A device path (an RS-232/485 adapter, or one end of a pseudo-terminal) and its baud rate.
    Path(String, u32),
    /// A new pseudo-terminal: the arm keeps one end, clients open [`VirtualArm::serial_path`].
    Pty,
}

/// How the loop has kept time, and the traffic so far.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Status {
    /// Simulated time, s.
    pub time: f64,
    /// Periods run.
    pub periods: u64,
    /// Periods that started more than one period after they were due.
    pub late_periods: u64,
    /// The latest start of a period after its due time, s.
    pub max_lateness: f64,
    /// Times the schedule was started afresh.
    pub resyncs: u64,
    /// Simulated time over wall time since the start.
    pub real_time_factor: f64,
    /// Mean time per period spent computing (physics, packets, heartbeats), s.
    pub busy_per_period: f64,
    /// Clients remembered.
    pub clients: usize,
    /// Traffic.
    pub counters: Counters,
    /// Datagrams or serial writes that failed to send.
    pub send_errors: u64,
    /// Writes of the state file that failed (the obstacles stay set in the running arm).
    pub state_errors: u64,
}

impl Status {
    /// The period over the mean busy time: how many times faster than real time the loop could run.
    pub fn margin(&self) -> f64 {
        PERIOD / self.busy_per_period
    }
}

/// The arm's state at each period (when tracing).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Simulated time, s.
    pub t: Vec<f64>,
    /// Joint positions, model `q`, `dof` per period.
    pub q: Vec<f64>,
    /// Joint velocities, `dof` per period.
    pub v: Vec<f64>,
    /// Applied joint torques, `dof` per period.
    pub torque: Vec<f64>,
    /// Jaw opening, m.
    pub jaw: Vec<f64>,
}

struct Shared {
    status: Mutex<Status>,
    trace: Mutex<Trace>,
}

/// A running virtual arm.
pub struct VirtualArm {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<(), String>>>,
    shared: Arc<Shared>,
    udp: Option<SocketAddr>,
    serial_path: Option<String>,
}

type Port = Box<dyn serialport::SerialPort>;

impl VirtualArm {
    /// Starts a virtual arm of `model` (owned by its thread) listening where `server` says.
    /// Errors (a busy port, a missing serial device, a model the firmware cannot run: see
    /// [`Firmware::new`]; a state file that cannot be read, is malformed or holds obstacles this
    /// arm cannot take) come back here, before anything runs.
    pub fn start(model: Model, firmware: FirmwareOptions, server: ServerOptions) -> Result<Self, String> {
        let mut check = Firmware::new(&model, &firmware).map_err(|e| e.to_string())?;
        let kept = match &server.state {
            Some(path) => {
                let kept = state::load(path)?;
                check.set_obstacles(kept).map_err(|e| format!("state file {}: {e}", path.display()))?;
                kept
            }
            None => Obstacles::default(),
        };
        drop(check);
        let udp = match server.udp {
            Some(addr) => {
                let socket = UdpSocket::bind(addr).map_err(|e| format!("udp: cannot bind {addr}: {e}"))?;
                socket.set_nonblocking(true).map_err(|e| format!("udp: {e}"))?;
                Some(socket)
            }
            None => None,
        };
        let udp_addr = udp.as_ref().map(|s| s.local_addr()).transpose().map_err(|e| e.to_string())?;
        let (serial, serial_path, keep_open): (Option<Port>, Option<String>, Option<Port>) = match &server.serial {
            None => (None, None, None),
            Some(Serial::Path(path, baud)) => {
                let port = serialport::new(path, *baud)
                    .timeout(Duration::from_millis(1))
                    .open()
                    .map_err(|e| format!("serial: cannot open {path}: {e}"))?;
                (Some(port), Some(path.clone()), None)
            }
            Some(Serial::Pty) => {
                let (master, slave) = serialport::TTYPort::pair().map_err(|e| format!("serial: cannot create a pseudo-terminal: {e}"))?;
                let path = slave.name().ok_or("serial: the pseudo-terminal has no name")?;
                (Some(Box::new(master)), Some(path), Some(Box::new(slave)))
            }
        };
        if udp.is_none() && serial.is_none() {
            return Err("the virtual arm needs a UDP address or a serial line".into());
        }
        let shared = Arc::new(Shared { status: Mutex::new(Status::default()), trace: Mutex::new(Trace::default()) });
        let stop = Arc::new(AtomicBool::new(false));
        let (thread_shared, thread_stop) = (shared.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name("bravo7-virtual-arm".into())
            .spawn(move || {
                let _pty_end = keep_open; // the other end of a pseudo-terminal stays open while we run
                let state = server.state.map(|path| (path, kept));
                run(&model, &firmware, udp, serial, server.trace_capacity, state, &thread_shared, &thread_stop)
            })
            .map_err(|e| e.to_string())?;
        Ok(VirtualArm { stop, thread: Some(thread), shared, udp: udp_addr, serial_path })
    }

    /// The bound UDP address.
    pub fn udp_addr(&self) -> Option<SocketAddr> {
        self.udp
    }

    /// The serial device clients open.
    pub fn serial_path(&self) -> Option<&str> {
        self.serial_path.as_deref()
    }

    /// Timekeeping and traffic so far.
    pub fn status(&self) -> Status {
        *self.shared.status.lock().expect("status lock")
    }

    /// The trace so far (empty unless a trace capacity was given).
    pub fn trace(&self) -> Trace {
        self.shared.trace.lock().expect("trace lock").clone()
    }

    /// True while the loop runs (it stops on [`VirtualArm::stop`] or an error).
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops the loop and returns its final status, or the error that stopped it.
    pub fn stop(&mut self) -> Result<Status, String> {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            thread.join().map_err(|_| "the virtual arm's thread panicked".to_string())??;
        }
        Ok(self.status())
    }
}

impl Drop for VirtualArm {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

/// Sends packets: replies to one address, broadcasts to every client and the serial line.
struct Outbox {
    udp: Option<UdpSocket>,
    serial: Option<Port>,
    clients: Vec<SocketAddr>,
    send_errors: u64,
}

impl Outbox {
    fn send_udp(&mut self, packet: &Packet, to: SocketAddr) {
        let mut frame = [0u8; MAX_FRAME];
        let n = packet.encode(&mut frame);
        self.udp_frame(&frame[..n], to);
    }

    fn send_serial(&mut self, packet: &Packet) {
        let mut frame = [0u8; MAX_FRAME];
        let n = packet.encode(&mut frame);
        self.serial_frame(&frame[..n]);
    }

    fn udp_frame(&mut self, frame: &[u8], to: SocketAddr) {
        if let Some(socket) = &self.udp {
            if socket.send_to(frame, to).is_err() {
                self.send_errors += 1;
            }
        }
    }

    fn serial_frame(&mut self, frame: &[u8]) {
        if let Some(port) = &mut self.serial {
            if port.write_all(frame).is_err() {
                self.send_errors += 1;
            }
        }
    }

    /// One packet to every client and the serial line, encoded once.
    fn broadcast(&mut self, packet: &Packet) {
        let mut frame = [0u8; MAX_FRAME];
        let n = packet.encode(&mut frame);
        for k in 0..self.clients.len() {
            let to = self.clients[k];
            self.udp_frame(&frame[..n], to);
        }
        self.serial_frame(&frame[..n]);
    }

    fn remember(&mut self, client: SocketAddr) {
        if !self.clients.contains(&client) {
            if self.clients.len() == MAX_CLIENTS {
                self.clients.remove(0);
            }
            self.clients.push(client);
        }
    }
}

fn feed_frames(firmware: &mut Firmware, reader: &mut FrameReader, bytes: &[u8], mut send: impl FnMut(Packet)) {
    let before = reader.oversized;
    reader.feed(bytes, |frame| match Packet::decode(frame) {
        Ok(packet) => firmware.handle(&packet, &mut send),
        Err(error) => firmware.reject(error),
    });
    firmware.reject_oversized((reader.oversized - before) as u64);
}

/// Writes the state file if the obstacles changed since it was last written (a failure is
/// counted; the next change tries again).
fn keep_state(firmware: &Firmware, state: &Option<(PathBuf, Obstacles)>, saved: &mut u64, status: &mut Status) {
    if let Some((path, _)) = state {
        if firmware.obstacle_changes() != *saved {
            *saved = firmware.obstacle_changes();
            if state::save(path, firmware.obstacles()).is_err() {
                status.state_errors += 1;
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run(
    model: &Model,
    options: &FirmwareOptions,
    udp: Option<UdpSocket>,
    serial: Option<Port>,
    trace_capacity: usize,
    state: Option<(PathBuf, Obstacles)>,
    shared: &Shared,
    stop: &AtomicBool,
) -> Result<(), String> {
    let mut firmware = Firmware::new(model, options).map_err(|e| e.to_string())?;
    if let Some((_, kept)) = &state {
        firmware.set_obstacles(*kept)?; // checked in start()
    }
    // The file already holds what was loaded: only a later change is written.
    let mut saved = firmware.obstacle_changes();
    let mut out = Outbox { udp, serial, clients: Vec::with_capacity(MAX_CLIENTS), send_errors: 0 };
    let mut serial_reader = FrameReader::default();
    let period = Duration::from_nanos(1_000_000);
    debug_assert_eq!(period.as_secs_f64(), PERIOD);
    // Packets waiting to be sent, reused (no allocation per datagram once grown).
    let mut replies: Vec<Packet> = Vec::with_capacity(256);
    let started = Instant::now();
    let mut origin = started;
    let mut scheduled: u64 = 0; // periods since `origin`
    let mut status = Status::default();
    let mut busy = Duration::ZERO;
    let mut buffer = [0u8; 2048];
    {
        // Room for the whole trace now, so recording never reallocates inside the loop.
        let mut trace = shared.trace.lock().expect("trace lock");
        trace.t.reserve(trace_capacity);
        let n = firmware.dof();
        trace.q.reserve(n * trace_capacity);
        trace.v.reserve(n * trace_capacity);
        trace.torque.reserve(n * trace_capacity);
        trace.jaw.reserve(trace_capacity);
    }
    while !stop.load(Ordering::Relaxed) {
        let due = origin + Duration::from_nanos(scheduled * 1_000_000);
        // Serve until the period is due: drain what has arrived, then nap briefly. (A socket read
        // timeout would be simpler, but Linux rounds SO_RCVTIMEO up to the scheduler tick — 4 ms —
        // and the loop would run in bursts; a short sleep is precise to about 0.1 ms.)
        loop {
            let mut idle = true;
            if let Some(socket) = &out.udp {
                match socket.recv_from(&mut buffer) {
                    Ok((n, from)) => {
                        idle = false;
                        let t0 = Instant::now();
                        out.remember(from);
                        let mut reader = FrameReader::default();
                        let datagram = &buffer[..n];
                        replies.clear();
                        feed_frames(&mut firmware, &mut reader, datagram, |p| replies.push(p));
                        if datagram.last() != Some(&0) {
                            feed_frames(&mut firmware, &mut reader, &[0], |p| replies.push(p));
                        }
                        for p in &replies {
                            out.send_udp(p, from);
                        }
                        keep_state(&firmware, &state, &mut saved, &mut status);
                        busy += t0.elapsed();
                    }
                    Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {}
                    // A client's port closed (ICMP unreachable) shows here on some systems: not ours to fail on.
                    Err(e) if matches!(e.kind(), ErrorKind::ConnectionRefused | ErrorKind::ConnectionReset) => {}
                    Err(e) => return Err(format!("udp: {e}")),
                }
            }
            if let Some(port) = &mut out.serial {
                let available = port.bytes_to_read().unwrap_or(0) as usize;
                if available > 0 {
                    idle = false;
                    let want = available.min(buffer.len());
                    match port.read(&mut buffer[..want]) {
                        Ok(n) if n > 0 => {
                            let t0 = Instant::now();
                            replies.clear();
                            feed_frames(&mut firmware, &mut serial_reader, &buffer[..n], |p| replies.push(p));
                            for p in &replies {
                                out.send_serial(p);
                            }
                            keep_state(&firmware, &state, &mut saved, &mut status);
                            busy += t0.elapsed();
                        }
                        Ok(_) => {}
                        Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {}
                        Err(e) => return Err(format!("serial: {e}")),
                    }
                }
            }
            let now = Instant::now();
            if now >= due {
                break;
            }
            if idle {
                std::thread::sleep((due - now).min(NAP));
            }
        }
        // The period.
        let t0 = Instant::now();
        let lateness = t0 - due;
        if lateness > RESYNC_AFTER {
            status.resyncs += 1;
            origin = t0;
            scheduled = 0;
        }
        if lateness > period {
            status.late_periods += 1;
        }
        status.max_lateness = status.max_lateness.max(lateness.as_secs_f64());
        firmware.step().map_err(|e| format!("physics: {e}"))?;
        replies.clear();
        firmware.heartbeat(&mut |p| replies.push(p));
        for p in &replies {
            out.broadcast(p);
        }
        scheduled += 1;
        status.periods += 1;
        busy += t0.elapsed();
        status.time = firmware.time();
        status.real_time_factor = status.time / started.elapsed().as_secs_f64();
        status.busy_per_period = busy.as_secs_f64() / status.periods as f64;
        status.clients = out.clients.len();
        status.counters = firmware.counters();
        status.send_errors = out.send_errors;
        *shared.status.lock().expect("status lock") = status;
        if trace_capacity > 0 {
            let mut trace = shared.trace.lock().expect("trace lock");
            if trace.t.len() < trace_capacity {
                trace.t.push(firmware.time());
                trace.q.extend_from_slice(firmware.q());
                trace.v.extend_from_slice(firmware.v());
                trace.torque.extend_from_slice(firmware.torque());
                trace.jaw.push(firmware.jaws().0);
            }
        }
    }
    Ok(())
}
