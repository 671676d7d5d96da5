//! How a command ends: its exit code, its errors on stderr and its lines on stdout.

use std::io::Write;
use std::process::ExitCode;

use nix::sys::signal::Signal;

use crate::error::InputError;

/// The exit codes of every command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// 0: done; `run`: the mechanism opened; `sweep`, `suite`: every run opened.
    Done,
    /// 1: a run ended without opening (`sweep`, `suite`: some run did).
    NotOpened,
    /// 2: invalid input or usage; nothing was simulated or written.
    InvalidInput,
    /// 3: an output could not be written in full (disk full, device error).
    OutputFailed,
    /// 128 + the signal's number: stopped cleanly by SIGINT (130), SIGTERM (143) or SIGHUP (129).
    Interrupted(Signal),
}

impl Exit {
    /// [`Exit::Done`] when every run opened, else [`Exit::NotOpened`].
    pub fn of_runs(all_opened: bool) -> Exit {
        if all_opened { Exit::Done } else { Exit::NotOpened }
    }

    /// The exit after the first signal this process received.
    pub fn interrupted() -> Exit {
        Exit::Interrupted(crate::interrupt::received())
    }

    pub fn code(self) -> u8 {
        match self {
            Exit::Done => 0,
            Exit::NotOpened => 1,
            Exit::InvalidInput => 2,
            Exit::OutputFailed => 3,
            Exit::Interrupted(signal) => 128 + signal as u8,
        }
    }
}

impl From<Exit> for ExitCode {
    fn from(exit: Exit) -> ExitCode {
        ExitCode::from(exit.code())
    }
}

/// Prints an input error in the contract's format: [`Exit::InvalidInput`].
pub fn report_input_error(error: &InputError) -> Exit {
    eprintln!("error: {error}");
    Exit::InvalidInput
}

/// Prints a failed output (`error: <path>: <flag>: <reason>`): [`Exit::OutputFailed`].
pub fn report_output_error(error: &InputError) -> Exit {
    eprintln!("error: {error}");
    Exit::OutputFailed
}

/// Writes a line to stdout; a reader that closed the pipe (`| head`) is not an error.
pub fn emit(text: &str) {
    let _ = writeln!(std::io::stdout().lock(), "{text}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_are_the_documented_ones() {
        let codes = [Exit::Done, Exit::NotOpened, Exit::InvalidInput, Exit::OutputFailed].map(Exit::code);
        assert_eq!(codes, [0, 1, 2, 3]);
        let signals = [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP].map(|s| Exit::Interrupted(s).code());
        assert_eq!(signals, [130, 143, 129]);
    }
}
