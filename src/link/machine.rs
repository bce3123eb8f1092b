//! The one calling shape of the link's state machines ([`Peer`](super::peer::Peer),
//! [`Monitor`](super::monitor::Monitor), [`Upload`](super::upload::Upload),
//! [`Approval`](super::approval::Approval)): `handle(now, LinkInput) -> Output<Event>`.
//!
//! Time is passed in as [`Micros`]; a machine that wants to be called again asks for it with
//! an absolute `wake_at` and checks on [`LinkInput::Tick`] whether its own deadline has passed, so
//! an early or extra tick is harmless and the driver can keep one timer for all of them.

use super::dialect::MavMessage;

/// The machines' clock: microseconds since the Unix epoch, read off a monotonic clock that
/// the driver anchors to the wall clock once (so GPS fixes carry Unix time and a wall-clock
/// step does not fire every timer at once).
pub type Micros = u64;

/// Microseconds in a [`std::time::Duration`], saturating.
pub fn micros(d: std::time::Duration) -> Micros {
    d.as_micros().min(u64::MAX as u128) as u64
}

/// The wall clock now, µs since the Unix epoch (0 if the clock is before it).
pub fn unix_now_us() -> Micros {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(micros)
        .unwrap_or(0)
}

/// An input to a machine.
#[derive(Debug, Clone, Copy)]
pub enum LinkInput<'a> {
    /// A decoded message and its sender (system, component).
    Message(u8, u8, &'a MavMessage),
    /// Time passed; a machine acts on its deadlines that are due at `now`.
    Tick,
    /// The owner gives up (a transfer is cancelled, a wait abandoned).
    Cancel,
}

/// What a machine wants done after an input.
#[derive(Debug, Clone, PartialEq)]
pub struct Output<E> {
    /// Messages to send now, in order.
    pub send: Vec<MavMessage>,
    /// Call again with [`LinkInput::Tick`] at (or after) this time; `None`: no deadline pending.
    pub wake_at: Option<Micros>,
    /// What happened, for the owner.
    pub events: Vec<E>,
}

impl<E> Default for Output<E> {
    fn default() -> Self {
        Output {
            send: Vec::new(),
            wake_at: None,
            events: Vec::new(),
        }
    }
}

impl<E> Output<E> {
    /// Nothing to send or report, next call wanted at `wake_at`.
    pub fn wake(wake_at: Option<Micros>) -> Self {
        Output {
            wake_at,
            ..Output::default()
        }
    }

    /// Fold a later output of the same machine into this one (sends and events appended,
    /// the later deadline wins).
    pub fn merge(&mut self, later: Output<E>) {
        self.send.extend(later.send);
        self.events.extend(later.events);
        self.wake_at = later.wake_at;
    }
}
