//! Scripted input for tests and demos (`sinew view --script FILE`): at given frames, text
//! typed, keys pressed and clicks in the 3D view, fed to the viewer as the window system's
//! events are (egui input events), so that the same code handles them.
//!
//! One step a line: `FRAME ACTION [ARGS]`, `#` comments. Actions: `focus-path` (puts the
//! keyboard in the path field), `type TEXT` (the rest of the line), `key NAME` (an egui key
//! name: `Enter`, `Space`, `ArrowRight`, `Home`, `F1`, `2`, `F`, …), `click-view X Y`
//! (a left click at fractions X, Y of the 3D view's width and height, from its top left),
//! `click-bone NAME` (a left click where that bone's joint is drawn), `scroll DY` (the
//! wheel over the 3D view, points; positive zooms in), `drop PATH` (a file dropped on the
//! window). A click presses on its frame and releases on the next, as a hand does.

/// What a step does.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Gives the path field the keyboard.
    FocusPath,
    /// Types text.
    Type(String),
    /// Presses and releases a key.
    Key(egui::Key),
    /// A left click in the 3D view at fractions of its size.
    ClickView(f32, f32),
    /// A left click where the named bone's joint is drawn.
    ClickBone(String),
    /// The mouse wheel over the 3D view (points; positive zooms in).
    Scroll(f32),
    /// A file dropped on the window.
    Drop(std::path::PathBuf),
}

/// One scripted step: `action` before frame `frame` is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The frame (counted from 0).
    pub frame: u32,
    /// What happens.
    pub action: Action,
}

/// Parses a script; errors name the line and what was expected.
pub fn parse(text: &str) -> Result<Vec<Step>, String> {
    let mut steps = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let err = |what: &str| format!("line {}: expected {what}, found '{line}'", i + 1);
        let (frame, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| err("FRAME ACTION"))?;
        let frame: u32 = frame.parse().map_err(|_| err("a frame number first"))?;
        let rest = rest.trim_start();
        let (name, args) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
        let action = match name {
            "focus-path" => Action::FocusPath,
            "type" => Action::Type(args.to_string()),
            "key" => {
                Action::Key(egui::Key::from_name(args.trim()).ok_or_else(|| {
                    err("an egui key name (Enter, Space, ArrowRight, F1, 2, ...)")
                })?)
            }
            "click-view" => {
                let v: Vec<f32> = args
                    .split_whitespace()
                    .map(|a| a.parse::<f32>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| err("two fractions after click-view"))?;
                match v[..] {
                    [x, y] if (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y) => {
                        Action::ClickView(x, y)
                    }
                    _ => return Err(err("two fractions 0..1 after click-view")),
                }
            }
            "click-bone" if !args.trim().is_empty() => Action::ClickBone(args.trim().to_string()),
            "scroll" => Action::Scroll(
                args.trim()
                    .parse()
                    .map_err(|_| err("a number after scroll"))?,
            ),
            "drop" if !args.trim().is_empty() => Action::Drop(args.trim().into()),
            _ => {
                return Err(err(
                    "focus-path, type, key, click-view, click-bone NAME, scroll DY or drop PATH",
                ));
            }
        };
        steps.push(Step { frame, action });
    }
    Ok(steps)
}

/// The egui events of `action` for this frame and for the next (a click's release), with
/// the 3D view at `view` (points) and `joint` placing a bone's joint in it (points).
pub(super) fn events(
    action: &Action,
    view: egui::Rect,
    joint: impl Fn(&str) -> Option<egui::Pos2>,
) -> (Vec<egui::Event>, Vec<egui::Event>) {
    let key = |key: egui::Key, pressed: bool| egui::Event::Key {
        key,
        physical_key: None,
        pressed,
        repeat: false,
        modifiers: egui::Modifiers::NONE,
    };
    let click = |pos: egui::Pos2| {
        let button = |pressed| egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        };
        (
            vec![egui::Event::PointerMoved(pos), button(true)],
            vec![button(false)],
        )
    };
    match action {
        Action::FocusPath | Action::Drop(_) => (Vec::new(), Vec::new()),
        Action::Scroll(dy) => (
            vec![
                egui::Event::PointerMoved(view.center()),
                egui::Event::MouseWheel {
                    unit: egui::MouseWheelUnit::Point,
                    delta: egui::vec2(0.0, *dy),
                    phase: egui::TouchPhase::Move,
                    source: egui::MouseWheelSource::Wheel,
                    modifiers: egui::Modifiers::NONE,
                },
            ],
            Vec::new(),
        ),
        Action::Type(t) => (vec![egui::Event::Text(t.clone())], Vec::new()),
        Action::Key(k) => (vec![key(*k, true), key(*k, false)], Vec::new()),
        Action::ClickView(x, y) => {
            click(view.min + egui::vec2(view.width() * x, view.height() * y))
        }
        Action::ClickBone(name) => match joint(name) {
            Some(pos) => click(pos),
            None => (Vec::new(), Vec::new()),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_parse_and_refuse_with_the_line() {
        let s =
            parse("# a test\n3 focus-path\n4 type a b.glb\n5 key Enter\n9 click-view 0.5 0.25\n")
                .unwrap();
        assert_eq!(s.len(), 4);
        assert_eq!(s[1].action, Action::Type("a b.glb".into()));
        assert_eq!(s[2].action, Action::Key(egui::Key::Enter));
        assert_eq!(
            s[3],
            Step {
                frame: 9,
                action: Action::ClickView(0.5, 0.25)
            }
        );
        assert!(
            parse("x key Enter")
                .unwrap_err()
                .starts_with("line 1: expected a frame number")
        );
        assert!(
            parse("\n2 key Nope")
                .unwrap_err()
                .starts_with("line 2: expected an egui key")
        );
        assert!(parse("2 click-view 2 0").is_err());
        assert!(
            parse("2 jump")
                .unwrap_err()
                .contains("focus-path, type, key, click-view")
        );
        assert_eq!(
            parse("7 click-bone hand_l").unwrap()[0].action,
            Action::ClickBone("hand_l".into())
        );
        assert!(parse("7 click-bone").is_err());
    }
}
