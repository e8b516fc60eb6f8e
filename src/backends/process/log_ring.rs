//! The last lines of a child's log output: drained from its pipes on threads into a bounded
//! ring, or read back from the end of the log file the child writes itself.

use std::collections::VecDeque;
use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Last lines of the child's log output, shared with the drain threads.
#[derive(Debug)]
pub(super) struct LogRing {
    state: Mutex<RingState>,
    changed: Condvar,
}

#[derive(Debug)]
struct RingState {
    lines: VecDeque<String>,
    capacity: usize,
    /// Drain threads still reading.
    open_streams: usize,
    /// The log file the child writes itself; its end is the source of the last lines.
    log_path: Option<PathBuf>,
}

impl LogRing {
    /// A ring of the last `capacity` lines (at least one) of `open_streams` drained streams,
    /// or of the log file `log_path` the child writes itself.
    pub(super) fn new(capacity: usize, open_streams: usize, log_path: Option<PathBuf>) -> Self {
        LogRing {
            state: Mutex::new(RingState {
                lines: VecDeque::with_capacity(capacity.max(1)),
                capacity: capacity.max(1),
                open_streams,
                log_path,
            }),
            changed: Condvar::new(),
        }
    }

    /// Take whole lines (`text` ends with a newline or is a stream's unterminated last
    /// line) into the ring.
    pub(super) fn push_lines(&self, text: &[u8]) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let keep = st.capacity;
        // Only the last `capacity` lines can survive: skip the rest without allocating.
        let body = text.strip_suffix(b"\n").unwrap_or(text);
        let mut lines: Vec<&[u8]> = body.rsplit(|&c| c == b'\n').take(keep).collect();
        lines.reverse();
        for line in lines {
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            if st.lines.len() == keep {
                st.lines.pop_front();
            }
            st.lines
                .push_back(String::from_utf8_lossy(line).into_owned());
        }
    }

    pub(super) fn close_stream(&self) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        st.open_streams = st.open_streams.saturating_sub(1);
        self.changed.notify_all();
    }

    /// Wait until every log stream reached EOF, at most `timeout`.
    pub(super) fn wait_closed(&self, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        while st.open_streams > 0 {
            let now = Instant::now();
            if now >= deadline {
                return;
            }
            st = match self.changed.wait_timeout(st, deadline - now) {
                Ok((g, _)) => g,
                Err(e) => e.into_inner().0,
            };
        }
    }

    pub(super) fn text(&self) -> String {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(path) = &st.log_path {
            return tail_lines(path, st.capacity);
        }
        st.lines
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// Bytes read back from the end of a log file for its last lines.
const TAIL_BYTES: u64 = 64 * 1024;

/// The last `n` lines of the file at `path` (at most [`TAIL_BYTES`] of it), oldest first;
/// empty when it cannot be read.
fn tail_lines(path: &Path, n: usize) -> String {
    let Ok(mut f) = File::open(path) else {
        return String::new();
    };
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    let start = len.saturating_sub(TAIL_BYTES);
    let mut buf = Vec::new();
    if f.seek(SeekFrom::Start(start)).is_err() || f.read_to_end(&mut buf).is_err() {
        return String::new();
    }
    let text = String::from_utf8_lossy(&buf);
    let mut lines: Vec<&str> = text.lines().collect();
    if start > 0 && !lines.is_empty() {
        // The first line was cut by the window.
        lines.remove(0);
    }
    let from = lines.len().saturating_sub(n);
    lines[from..]
        .iter()
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Size of a drain thread's read buffer; a line longer than this is split.
const DRAIN_BUFFER: usize = 64 * 1024;

pub(super) fn spawn_drain<R: Read + Send + 'static>(
    program: &str,
    stream: &str,
    mut reader: R,
    ring: Arc<LogRing>,
) -> JoinHandle<()> {
    let name = format!("{program}-{stream}");
    let spawned = std::thread::Builder::new().name(name).spawn({
        let ring = Arc::clone(&ring);
        move || {
            // One read per wake-up, whole lines into the ring.
            let mut buf = vec![0u8; DRAIN_BUFFER];
            let mut filled = 0;
            loop {
                match reader.read(&mut buf[filled..]) {
                    Ok(0) => break,
                    Ok(k) => filled += k,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(_) => break,
                }
                let cut = match buf[..filled].iter().rposition(|&c| c == b'\n') {
                    Some(p) => p + 1,
                    None if filled == buf.len() => filled,
                    None => continue,
                };
                ring.push_lines(&buf[..cut]);
                buf.copy_within(cut..filled, 0);
                filled -= cut;
            }
            if filled > 0 {
                ring.push_lines(&buf[..filled]);
            }
            ring.close_stream();
        }
    });
    match spawned {
        Ok(h) => h,
        Err(_) => {
            // No thread: the stream is not drained; count it closed so waits end.
            ring.close_stream();
            std::thread::spawn(|| {})
        }
    }
}
