//! `jetflex view --script FILE`: input events played into the window's own input path (egui's
//! raw input, as the keyboard and mouse deliver them), each at a simulated time. The
//! simulation holds at an event's time until the event has been delivered, so a scripted
//! session is the same run every time: tests drive the sandbox this way, and a user can
//! replay a demonstration.
//!
//! One event a line, `#` starts a comment, times non-decreasing:
//!
//! ```text
//! # time_s  event
//! 0.5  press @chassis ctrl     # left button down on where `chassis` is drawn, ctrl held
//! 0.5  move-by 0 -40           # the pointer moves (pixels of the 3D view)
//! 1.5  release
//! 2.0  key Backspace           # a key press (egui's key names), e.g. `key S ctrl`
//! 2.0  move 320 240            # the pointer to pixel (320, 240) of the 3D view
//! ```
//!
//! `press` takes `right` for the right button; `press`, `move` and `key` take `ctrl` and
//! `shift` (held until the next event). `@NAME` is the drawn centre of a body or object, or
//! of an actuator's tip segment, when the event is delivered.

use std::path::Path;

use crate::error::{Error, Result};

/// Where the pointer goes.
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    /// A pixel of the 3D view.
    Pixel(f32, f32),
    /// This many pixels from where it is.
    By(f32, f32),
    /// Where a body, object or actuator of this name is drawn.
    Named(String),
}

/// One event.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// A button goes down at a place (the right one with `right`).
    Press {
        /// Where.
        at: Place,
        /// The right button.
        right: bool,
    },
    /// The pointer moves.
    Move(Place),
    /// The pressed button comes up where the pointer is.
    Release,
    /// A key is pressed and released.
    Key(egui::Key),
}

/// An event at a simulated time, with the modifiers held.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// Simulated time (s).
    pub t: f64,
    /// What happens.
    pub action: Action,
    /// Ctrl held.
    pub ctrl: bool,
    /// Shift held.
    pub shift: bool,
}

use eframe::egui;

/// Reads a script file.
pub fn load(path: &Path) -> Result<Vec<Event>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        action: "cannot read the script (check the path)",
        source,
    })?;
    parse(&text).map_err(|(line, message)| Error::BadArgument {
        arg: "--script",
        message: format!("{}:{line}: {message}", path.display()),
    })
}

/// Parses a script; an error names its line.
pub fn parse(text: &str) -> std::result::Result<Vec<Event>, (usize, String)> {
    let mut out: Vec<Event> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let words: Vec<&str> = raw
            .split('#')
            .next()
            .unwrap_or("")
            .split_whitespace()
            .collect();
        if words.is_empty() {
            continue;
        }
        let err = |m: String| (line, m);
        let t: f64 = words[0]
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| err(format!("`{}` is not a time in seconds ≥ 0", words[0])))?;
        if let Some(prev) = out.last()
            && t < prev.t
        {
            return Err(err(format!(
                "time {t} s comes before the previous event's {} s: keep times non-decreasing",
                prev.t
            )));
        }
        let verb = *words.get(1).ok_or_else(|| {
            err("an event is missing after the time: press, move, move-by, release or key".into())
        })?;
        let mut rest: Vec<&str> = words[2..].to_vec();
        let mut flag = |name: &str| {
            let had = rest.contains(&name);
            rest.retain(|w| *w != name);
            had
        };
        let (ctrl, shift, right) = (flag("ctrl"), flag("shift"), flag("right"));
        let number = |w: &str| -> std::result::Result<f32, (usize, String)> {
            w.parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| (line, format!("`{w}` is not a number of pixels")))
        };
        let place = |rest: &[&str], by: bool| -> std::result::Result<Place, (usize, String)> {
            match rest {
                [name] if !by && name.starts_with('@') && name.len() > 1 => {
                    Ok(Place::Named(name[1..].to_string()))
                }
                [x, y] => {
                    let (x, y) = (number(x)?, number(y)?);
                    Ok(if by {
                        Place::By(x, y)
                    } else {
                        Place::Pixel(x, y)
                    })
                }
                _ => Err((
                    line,
                    if by {
                        "move-by takes DX DY (pixels)".to_string()
                    } else {
                        format!("`{verb}` takes X Y (pixels of the 3D view) or @NAME")
                    },
                )),
            }
        };
        let action = match verb {
            "press" => Action::Press {
                at: place(&rest, false)?,
                right,
            },
            "move" => Action::Move(place(&rest, false)?),
            "move-by" => Action::Move(place(&rest, true)?),
            "release" if rest.is_empty() => Action::Release,
            "key" => match rest.as_slice() {
                [k] => Action::Key(egui::Key::from_name(k).ok_or_else(|| {
                    err(format!(
                        "`{k}` is not a key name (e.g. Space, Backspace, ArrowLeft, B, S)"
                    ))
                })?),
                _ => return Err(err("key takes one key name, e.g. `key Space`".into())),
            },
            other => {
                return Err(err(format!(
                    "unknown event `{other}` (or stray words after it): use press, move, move-by, release or key"
                )));
            }
        };
        if right && !matches!(action, Action::Press { .. }) {
            return Err(err("`right` goes with press".into()));
        }
        out.push(Event {
            t,
            action,
            ctrl,
            shift,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_script_reads_and_its_errors_name_the_line() {
        let s = parse("# drag\n0.5 press @chassis ctrl\n0.5 move-by 0 -40\n1.5 release\n2 key S ctrl\n2 move 3 4\n")
            .unwrap();
        assert_eq!(s.len(), 5);
        assert_eq!(
            s[0].action,
            Action::Press {
                at: Place::Named("chassis".into()),
                right: false
            }
        );
        assert!(s[0].ctrl && !s[1].ctrl);
        assert_eq!(s[1].action, Action::Move(Place::By(0.0, -40.0)));
        assert_eq!(s[3].action, Action::Key(egui::Key::S));
        assert_eq!(s[4].action, Action::Move(Place::Pixel(3.0, 4.0)));
        for (bad, says) in [
            ("x press 1 2", "1: `x` is not a time"),
            ("1 press 1 2\n0.5 release", "2: time 0.5 s comes before"),
            ("1 jump", "1: unknown event `jump`"),
            ("1 key Hyper", "not a key name"),
            ("1 move 3", "takes X Y"),
            ("1 release right", "`right` goes with press"),
        ] {
            let (line, m) = parse(bad).unwrap_err();
            let got = format!("{line}: {m}");
            assert!(got.contains(says), "{bad:?}: {got}");
        }
    }
}
