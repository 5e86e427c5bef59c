//! The thread that owns the MCAP file, fed by a bounded queue, so compression and disk never
//! stall the receiving loop.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::Duration;

use brswarm_live::LiveServer;
use brswarm_record::{ChannelId, RecordError, RecorderStats};

use brswarm_scene::RunRecording;

use crate::{RecorderError, RecorderProgress};

/// How often an idle writer checks whether the open chunk is due for flushing.
const IDLE_POLL: Duration = Duration::from_millis(100);

/// Spare encode buffers kept for reuse.
const POOL: usize = 256;

/// What the receiving loop hands the writer.
pub(crate) enum WriterCommand {
    /// One postcard-encoded sample.
    Message {
        /// Its channel.
        channel: ChannelId,
        /// Receive time, ns since the Unix epoch.
        log_time_ns: u64,
        /// The sample header's wall time.
        publish_time_ns: u64,
        /// Postcard bytes (returned to the pool once written).
        data: Vec<u8>,
    },
    /// Write the stats and the summary, then exit.
    Finish {
        /// Samples known lost per channel.
        dropped: Vec<(ChannelId, u64)>,
        /// Extra stats keys.
        extra: BTreeMap<String, String>,
    },
}

/// The receiving side's handle on the writer thread.
pub(crate) struct WriterThread {
    queue: SyncSender<WriterCommand>,
    pool: Receiver<Vec<u8>>,
    thread: JoinHandle<Result<RecorderStats, RecordError>>,
    /// Times the queue was full and the receiving loop had to wait for the writer.
    pub(crate) backpressure: u64,
}

impl WriterThread {
    /// Moves `recorder` to a new thread that writes what [`send`](Self::send) queues (at most
    /// `capacity` commands in flight). With `live`, the view goes to the live server too, and
    /// its counters (`live.*`) into the stats at the finish.
    pub(crate) fn spawn(
        mut recorder: RunRecording<BufWriter<File>>,
        capacity: usize,
        progress: Arc<RecorderProgress>,
        live: Option<Arc<LiveServer>>,
    ) -> Result<Self, RecorderError> {
        if let Some(l) = &live {
            recorder.set_view_sink(Box::new(crate::live_view::LiveSink(l.clone())));
        }
        let (queue, commands) = mpsc::sync_channel(capacity);
        let (give_back, pool) = mpsc::sync_channel(POOL);
        let thread = std::thread::Builder::new()
            .name("recorder-writer".into())
            .spawn(move || write_loop(recorder, commands, give_back, progress, live))
            .map_err(RecorderError::Spawn)?;
        Ok(Self { queue, pool, thread, backpressure: 0 })
    }

    /// An empty buffer to encode a sample into (reused when the writer gave one back).
    pub(crate) fn buffer(&self) -> Vec<u8> {
        let mut buf = self.pool.try_recv().unwrap_or_default();
        buf.clear();
        buf
    }

    /// Queues `command`; waits (counting [`backpressure`](Self::backpressure)) when the queue
    /// is full.
    pub(crate) fn send(&mut self, command: WriterCommand) -> Result<(), RecorderError> {
        match self.queue.try_send(command) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(command)) => {
                self.backpressure += 1;
                self.queue.send(command).map_err(|_| RecorderError::WriterGone)
            }
            Err(TrySendError::Disconnected(_)) => Err(RecorderError::WriterGone),
        }
    }

    /// Finishes the file (after everything queued) and returns its stats.
    pub(crate) fn finish(
        mut self,
        dropped: Vec<(ChannelId, u64)>,
        mut extra: BTreeMap<String, String>,
    ) -> Result<RecorderStats, RecorderError> {
        extra.insert("writer_backpressure".into(), self.backpressure.to_string());
        // A writer that already failed has hung up: its own error is the one to report.
        let _ = self.send(WriterCommand::Finish { dropped, extra });
        self.join()
    }

    /// Waits for the thread (after a failure to queue) and returns its result.
    pub(crate) fn join(self) -> Result<RecorderStats, RecorderError> {
        drop(self.queue);
        match self.thread.join() {
            Ok(Ok(stats)) => Ok(stats),
            Ok(Err(e)) => Err(e.into()),
            Err(_) => Err(RecorderError::WriterPanicked),
        }
    }
}

fn write_loop(
    mut recorder: RunRecording<BufWriter<File>>,
    commands: Receiver<WriterCommand>,
    give_back: SyncSender<Vec<u8>>,
    progress: Arc<RecorderProgress>,
    live: Option<Arc<LiveServer>>,
) -> Result<RecorderStats, RecordError> {
    lower_priority();
    loop {
        match commands.recv_timeout(IDLE_POLL) {
            Ok(WriterCommand::Message { channel, log_time_ns, publish_time_ns, data }) => {
                recorder.write_raw(channel, log_time_ns, publish_time_ns, &data)?;
                progress.add_written(1);
                let _ = give_back.try_send(data);
            }
            Ok(WriterCommand::Finish { dropped, extra }) => {
                for (channel, n) in dropped {
                    recorder.add_dropped(channel, n)?;
                }
                recorder.stats_extra().extend(extra);
                // every view message is written (and logged live) by now
                drop(recorder.take_view_sink());
                if let Some(l) = &live {
                    l.stats().write_into(recorder.stats_extra());
                }
                return recorder.finish_file();
            }
            Err(RecvTimeoutError::Timeout) => {
                recorder.flush_if_due()?;
            }
            Err(RecvTimeoutError::Disconnected) => {
                // The receiving loop failed before finishing: keep what we have.
                recorder.stats_extra().insert("stop_reason".into(), "receiver-failed".into());
                return recorder.finish_file();
            }
        }
    }
}

/// Nice value of the writer thread: 10. Compressing and writing chunks can wait a few
/// milliseconds (the queue holds 1024 messages, about ten cycles of a 6-agent run), a
/// planner's best response in mid-round cannot: at nice 10 the writer yields the cores
/// to the planners during an IBR burst and catches up in the rest of the cycle, yet still
/// gets about a tenth of a busy core, so it never falls behind for good.
pub const WRITER_NICE: i32 = 10;

/// Lowers the calling thread's priority to [`WRITER_NICE`] (Linux: a thread's own nice
/// value). Failing is harmless (the thread keeps the default priority).
fn lower_priority() {
    // SAFETY: gettid has no preconditions.
    let tid = unsafe { libc::gettid() };
    // SAFETY: PRIO_PROCESS with a thread id of this process sets that thread's nice value;
    // raising one's own nice value needs no privilege.
    unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, WRITER_NICE) };
}
