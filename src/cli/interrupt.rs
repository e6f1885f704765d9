//! Interrupted commands leave nothing behind: on a signal whose default action ends the process
//! and that a program may catch ([`SIGNALS`]: SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1,
//! SIGUSR2, SIGALRM), the temporary files and folders of the outputs being written
//! ([`advisor::files`]) are removed, then the process dies by the same signal (its default
//! action), so that the shell sees the conventional status (130, 143, 129, …) and a script's
//! `trap` or a job scheduler sees the signal.
//!
//! How: [`install`] starts a thread that waits for the signals (signal-hook's self-pipe: the
//! handler itself only writes a byte, the cleanup runs as ordinary code in that thread). The
//! thread removes the registered temporaries and re-raises the signal while holding the
//! registry's lock ([`advisor::files::remove_temporaries`]): a rename into place runs under the
//! same lock, so an output is either renamed whole before the cleanup or never.

use signal_hook::consts::{SIGALRM, SIGHUP, SIGINT, SIGQUIT, SIGTERM, SIGUSR1, SIGUSR2};
use signal_hook::iterator::Signals;

/// The signals that end a command with its temporaries removed.
pub const SIGNALS: [i32; 7] = [SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM];

/// Catch [`SIGNALS`] for the rest of the run. Without a thread or the handler (an error of the
/// system), the signals keep their default action: the command still dies by them, only the
/// temporary files stay.
pub fn install() {
    let Ok(mut signals) = Signals::new(SIGNALS) else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("advisor-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let _held = advisor::files::remove_temporaries();
                // Dies by the signal; `exit` with 128 + signal if it cannot re-raise.
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        });
}
