//! The switch-off rule as an IEC 61131-3 Structured Text `FUNCTION_BLOCK` (`control --out-st`),
//! in the manner of a PLCopen motion block.
//!
//! **Handshake.** A rising edge of `Execute` starts a move to `Target_mm`; `Busy` is TRUE from
//! then until the rod has settled (its speed at or below the stop speed of the braking time for
//! [`crate::simulate::SETTLE_S`], the simulation's own rest criterion), when `Done` and
//! `InPosition` say it stopped within the tolerance. `Stop` puts the valve to centre at once
//! and aborts the move (`CommandAborted`); `Error` with an `ErrorID` (listed in the header
//! comment) ends a move that cannot be made or did not land, and `MoveTimeout_s` ends one that
//! takes too long (a rod that never reaches the switch point would otherwise keep the valve
//! open).
//!
//! **PLCopen's general rules** for a block driven by `Execute`: the inputs are read at its
//! rising edge; `Done`, `Error` (with `ErrorID`), `CommandAborted` and `InPosition` are reset
//! by its falling edge, and when `Execute` is FALSE already when the move ends they are set for
//! exactly one call and then reset (the call after the one that set them). A rising edge of
//! `Execute` while `Busy` is refused: the move under way is stopped (valve to centre) and the
//! block ends with `Error` and ErrorID 8 (a move restarted from a moving rod is not what was
//! proven). The targets the block accepts are those the proof covers: the move's target, or
//! every target of its proven range (`control --target A..B`: `{EXT|RET}_TARGET_MIN_MM ..
//! _MAX_MM`), and its start (the return move), each within `TARGET_MATCH_M`; any other is
//! refused with ErrorID 7 (run `control` for that move).
//!
//! **Switching.** Each call (once per scan of the task) reads the position and the speed and
//! looks the lead up in the table (linear between its points, the end values beyond), whose
//! leads already hold the scan's half period and the I/O delay (the leads of `control` are
//! fitted for them: `super::centred_delay_s`). With `--switch-by scan` the block centres the
//! valve in the first call where the distance still to go is at most the lead. With
//! `--switch-by compare` it writes the compare position `Target ∓ lead` once, when the distance
//! still to go is within [`COMPARE_ARM_SCANS`] scans of travel of the lead, and a high-speed
//! counter's compare output (or a hardware cam) wired to the valve switches it at that
//! position; the block follows in the next call. The kernel models both exactly
//! ([`crate::simulate::Controller`]), so the block does what the proof simulated.
//!
//! The tables are written as literal constants in an `IF`/`ELSIF` chain (no array
//! initialisers: not every IEC 61131-3 toolchain or parser reads them), values in mm and mm/s.

use super::rule_file::RuleFile;
use crate::problem::Direction;
use crate::simulate::{SwitchBy, COMPARE_ARM_SCANS, SETTLE_S};
use std::fmt::Write;

/// Default name of the generated block.
pub const BLOCK_NAME: &str = "FB_AdvisorStopOnTarget";

/// The default move timeout as a multiple of the proven worst cycle time plus the settling.
pub(crate) const MOVE_TIMEOUT_FACTOR: f64 = 2.0;

/// How close `Target_mm` must be to a proven target to be that target, m (the rounding of a
/// REAL target written in mm).
pub(crate) const TARGET_MATCH_M: f64 = 1e-6;

/// The block's error codes (`ErrorID`) and what each means.
pub const ERROR_CODES: [(u16, &str); 8] = [
    (1, "no table for the direction of the requested move"),
    (2, "target outside the stroke (closer to an end than the stroke margin)"),
    (3, "target within the minimum move: the distance to go is at most the lead at rest, so the rule would switch off before the rod moves"),
    (4, "move timeout: MoveTimeout_s passed before the rod settled (it never reached the switch point, or kept moving)"),
    (5, "task too slow: ScanTime_ms is longer than the scan time the rule was proven for"),
    (6, "settled outside the tolerance (a load, oil or controller outside what the rule was proven for)"),
    (7, "target not proven: the rule was proven for its move's target only (EXT_TARGET_MM, RET_TARGET_MM); run advisor control for another"),
    (8, "a rising edge of Execute while Busy: the move under way was stopped (valve to centre); start the next move after this one ends"),
];

/// A REAL literal: always with a decimal point (`2.0`, not `2`).
fn real(x: f64) -> String {
    let s = format!("{x:.4}");
    if s.contains('.') {
        s
    } else {
        format!("{s}.0")
    }
}

/// The Structured Text of `file`'s rules: the header comment, the declarations, the start of a
/// move, the cyclic switch-off and the settling.
pub fn structured_text(file: &RuleFile) -> String {
    let mut s = String::new();
    header(&mut s, file);
    let _ = writeln!(s, "FUNCTION_BLOCK {BLOCK_NAME}");
    declarations(&mut s, file);
    constants(&mut s, file);
    start_of_move(&mut s, file);
    cyclic(&mut s, file);
    let _ = writeln!(s, "OutputsShown := Done OR Error OR CommandAborted;");
    let _ = writeln!(s, "END_FUNCTION_BLOCK");
    s
}

/// The header's proof: the limits and physics, the task, the offsets checked, the delay, how
/// it switches, and what the checks found.
fn proof_lines(s: &mut String, file: &RuleFile) {
    let c = &file.controller;
    let p = &file.proof;
    let physics = if p.physics.is_empty() {
        "not recorded".to_string()
    } else {
        p.physics.join(" and ")
    };
    let _ = writeln!(
        s,
        "     tolerance +/-{:.3} mm, peak pressure <= {:.2} MPa, physics {physics},",
        file.tolerance_m * 1e3,
        file.pmax_pa / 1e6,
    );
    let how = match c.switch_by {
        SwitchBy::Scan => "switching by this block's Valve output",
        SwitchBy::Compare => "switching by a compare output at ComparePosition_mm",
    };
    let _ = writeln!(
        s,
        "     called every {:.3} ms (checked at {} offsets of the task against the move), I/O delay {:.3} ms, {how}.",
        c.scan_time_s * 1e3,
        p.scan_offsets,
        c.io_delay_s * 1e3,
    );
    let _ = writeln!(
        s,
        "   Checked: worst landing error {:.4} mm, worst cycle time {:.4} s{}.",
        p.worst_error_m * 1e3,
        p.worst_cycle_time_s,
        if p.feasible {
            ""
        } else {
            " -- NOT within the limits: do not use"
        }
    );
}

/// The header's problem: where it came from, its fingerprint, and how it differs from the
/// paper's.
fn problem_lines(s: &mut String, file: &RuleFile) {
    let pr = &file.problem;
    let _ = writeln!(
        s,
        "   Problem: {}, fingerprint {} (the machine the rule was proven on: its rule file carries it);",
        pr.origin, pr.fingerprint
    );
    let differs: Vec<String> = pr
        .differs_from_paper
        .iter()
        .map(|d| d.text("paper"))
        .collect();
    if differs.is_empty() {
        let _ = writeln!(
            s,
            "     the paper's actuator (no parameter differs from the paper's)."
        );
    } else {
        let _ = writeln!(
            s,
            "     differs from the paper's in {}.",
            differs.join(", ")
        );
    }
}

/// The comment above the block: what it does, the design, and the proof (move, masses,
/// directions, tolerance, scan time, I/O delay, physics), the wiring and the error codes.
fn header(s: &mut String, file: &RuleFile) {
    let d = &file.design;
    let c = &file.controller;
    let dirs: Vec<&str> = file.envelope.directions.iter().map(|d| d.name()).collect();
    let _ = writeln!(
        s,
        "(* {BLOCK_NAME}: stops a cylinder driven by a 4/3 valve (closed centre) on a target,"
    );
    let _ = writeln!(
        s,
        "   switching the valve to centre at a lead that depends on the measured speed."
    );
    let _ = writeln!(
        s,
        "   Generated by advisor control: re-run it to change the tables, do not edit them."
    );
    problem_lines(s, file);
    let [throttle_a, throttle_b] = d.throttle_statements();
    let _ = writeln!(
        s,
        "   Design: opening {:.4} mm, spool response time {:.2} ms, throttle A {throttle_a}, throttle B {throttle_b}.",
        d.opening_m * 1e3,
        d.response_time_s * 1e3,
    );
    let target = match file.target_range_m {
        None => format!("{:.1} mm", file.target_m * 1e3),
        Some([lo, hi]) => format!(
            "every target {:.1} mm .. {:.1} mm and back",
            lo * 1e3,
            hi * 1e3
        ),
    };
    let _ = writeln!(
        s,
        "   Proven for: the move {:.1} mm -> {target} ({}), loads {:.1} kg .. {:.1} kg,",
        file.from_m * 1e3,
        dirs.join(" and "),
        file.envelope.mass_min_kg,
        file.envelope.mass_max_kg,
    );
    proof_lines(s, file);
    let _ = writeln!(
        s,
        "   Call it once per cycle of a task of at most {:.3} ms (a shorter period is within the proof).",
        c.scan_time_s * 1e3
    );
    if c.switch_by == SwitchBy::Compare {
        let _ = writeln!(
            s,
            "   Wiring: a high-speed counter compare output (or hardware cam) that centres the valve while\n   CompareEnable is TRUE and the position is at or beyond ComparePosition_mm in the direction of the move\n   (level, not edge: it switches at once if the rod is already past)."
        );
    }
    let _ = writeln!(
        s,
        "   Lead = distance before the target at which the valve is centred, by linear interpolation in"
    );
    let _ = writeln!(
        s,
        "   the measured speed between the table points (the end values beyond them)."
    );
    let _ = writeln!(s, "   ErrorID:");
    for (code, what) in ERROR_CODES {
        match file.target_range_m {
            Some([lo, hi]) if code == 7 => {
                let _ = writeln!(
                    s,
                    "     7 target not proven: the rule was proven for the targets {:.1} mm .. {:.1} mm and the return to {:.1} mm only (the _TARGET_MIN_MM .. _TARGET_MAX_MM constants); run advisor control for another",
                    lo * 1e3,
                    hi * 1e3,
                    file.from_m * 1e3
                );
            }
            _ => {
                let _ = writeln!(s, "     {code} {what}");
            }
        }
    }
    let _ = writeln!(s, "*)");
}

/// The block's inputs, outputs and local variables.
fn declarations(s: &mut String, file: &RuleFile) {
    let compare = file.controller.switch_by == SwitchBy::Compare;
    let p = &file.proof;
    let timeout = (MOVE_TIMEOUT_FACTOR * (p.worst_cycle_time_s + SETTLE_S) * 10.0).ceil() / 10.0;
    let _ = writeln!(s, "VAR_INPUT");
    let _ = writeln!(
        s,
        "    Execute : BOOL;          (* rising edge: start a move to Target_mm *)"
    );
    let _ = writeln!(
        s,
        "    Stop : BOOL;             (* valve to centre at once, the move is aborted; no move starts while TRUE *)"
    );
    let _ = writeln!(
        s,
        "    Target_mm : REAL;        (* target position from the cap end, mm (read at the rising edge) *)"
    );
    let _ = writeln!(
        s,
        "    Position_mm : REAL;      (* rod position from the cap end, mm *)"
    );
    let _ = writeln!(
        s,
        "    Speed_mm_s : REAL;       (* rod speed, mm/s (sign ignored) *)"
    );
    let _ = writeln!(
        s,
        "    ScanTime_ms : REAL;      (* period of the task that calls the block, ms *)"
    );
    let _ = writeln!(
        s,
        "    MoveTimeout_s : REAL := {}; (* the move ends with ErrorID 4 after this long, s *)",
        real(timeout.max(0.1))
    );
    let _ = writeln!(s, "END_VAR");
    let _ = writeln!(s, "VAR_OUTPUT");
    let _ = writeln!(
        s,
        "    Valve : INT;             (* valve command: 1 extend (P->A, B->T), -1 retract (P->B, A->T), 0 centre (all ports closed) *)"
    );
    if compare {
        let _ = writeln!(
            s,
            "    CompareEnable : BOOL;    (* the compare output is armed with ComparePosition_mm *)"
        );
        let _ = writeln!(
            s,
            "    ComparePosition_mm : REAL; (* position at which the compare output centres the valve, mm *)"
        );
    }
    for line in [
        "    Busy : BOOL;             (* from the rising edge until the rod has settled *)",
        "    Done : BOOL;             (* the move ended and the rod settled within the tolerance *)",
        "    InPosition : BOOL;       (* settled within the tolerance of Target_mm *)",
        "    CommandAborted : BOOL;   (* the move was aborted by Stop *)",
        "    Error : BOOL;            (* the move could not be made or did not land: see ErrorID *)",
        "    ErrorID : INT;           (* 0, or the code listed in the header *)",
        "    Lead_mm : REAL;          (* lead at the measured speed, mm *)",
        "END_VAR",
        "VAR",
        "    ExecutePrev : BOOL;",
        "    OutputsShown : BOOL;     (* Done, Error or CommandAborted has been visible for a call *)",
        "    Extending : BOOL;",
        "    State : INT;             (* 0 idle, 1 valve open, 2 compare armed, 3 coasting to rest *)",
        "    Dir : INT;               (* valve command of the move *)",
        "    Goal_mm : REAL;          (* Target_mm latched at the rising edge, mm *)",
        "    ToGo_mm : REAL;          (* distance still to go, mm *)",
        "    v : REAL;                (* |speed|, mm/s *)",
        "    Elapsed_s : REAL;        (* time since the rising edge, s *)",
        "    Quiet_s : REAL;          (* time the speed has stayed at or below the stop speed, s *)",
        "END_VAR",
    ] {
        let _ = writeln!(s, "{line}");
    }
}

/// The lead at rest (the table's lowest speed) of `direction`, if it has a table, m.
fn lead_at_rest(file: &RuleFile, direction: Direction) -> Option<f64> {
    file.rules
        .iter()
        .find(|r| r.direction == direction)
        .and_then(|r| r.leads_m.first().copied())
}

/// The proof's constants.
fn constants(s: &mut String, file: &RuleFile) {
    let p = &file.proof;
    let c = &file.controller;
    let _ = writeln!(s, "VAR CONSTANT");
    let _ = writeln!(
        s,
        "    TOLERANCE_MM : REAL := {};",
        real(file.tolerance_m * 1e3)
    );
    let _ = writeln!(
        s,
        "    STOP_SPEED_MM_S : REAL := {}; (* at rest below this speed, as in the braking time *)",
        real(p.stop_speed_m_s * 1e3)
    );
    let _ = writeln!(
        s,
        "    SETTLE_S : REAL := {}; (* for this long *)",
        real(SETTLE_S)
    );
    let _ = writeln!(
        s,
        "    PROVEN_SCAN_TIME_MS : REAL := {};",
        real(c.scan_time_s * 1e3)
    );
    let _ = writeln!(
        s,
        "    MIN_TARGET_MM : REAL := {};",
        real(p.stroke_margin_m * 1e3)
    );
    let _ = writeln!(
        s,
        "    MAX_TARGET_MM : REAL := {};",
        real((p.stroke_m - p.stroke_margin_m) * 1e3)
    );
    for (dir, tag) in [(Direction::Extend, "EXT"), (Direction::Retract, "RET")] {
        if let Some(l) = lead_at_rest(file, dir) {
            let _ = writeln!(s, "    {tag}_MIN_MOVE_MM : REAL := {};", real(l * 1e3));
            match file.proven_move(dir).1 {
                [lo, hi] if lo == hi => {
                    let _ = writeln!(
                        s,
                        "    {tag}_TARGET_MM : REAL := {}; (* the proven target of this direction's move *)",
                        real(lo * 1e3)
                    );
                }
                [lo, hi] => {
                    let _ = writeln!(
                        s,
                        "    {tag}_TARGET_MIN_MM : REAL := {}; (* the proven targets of this direction's move: this .. *)",
                        real(lo * 1e3)
                    );
                    let _ = writeln!(
                        s,
                        "    {tag}_TARGET_MAX_MM : REAL := {}; (* .. to this *)",
                        real(hi * 1e3)
                    );
                }
            }
        }
    }
    let _ = writeln!(
        s,
        "    TARGET_MATCH_MM : REAL := {}; (* a target this close to a proven one is that one *)",
        real(TARGET_MATCH_M * 1e3)
    );
    if c.switch_by == SwitchBy::Compare {
        let _ = writeln!(
            s,
            "    ARM_SCANS : REAL := {}; (* the compare register is written this many scans of travel ahead *)",
            real(COMPARE_ARM_SCANS)
        );
    }
    let _ = writeln!(s, "END_VAR");
    let _ = writeln!(s);
}

/// A rising edge of Execute begins a move; Stop aborts one.
fn start_of_move(s: &mut String, file: &RuleFile) {
    let compare = file.controller.switch_by == SwitchBy::Compare;
    let disarm = if compare {
        " CompareEnable := FALSE;"
    } else {
        ""
    };
    speed_and_reset(s);
    let _ = writeln!(s, "IF Stop THEN");
    let _ = writeln!(
        s,
        "    (* valve to centre at once; a move under way is aborted *)"
    );
    let _ = writeln!(s, "    IF Busy THEN");
    let _ = writeln!(s, "        CommandAborted := TRUE;");
    let _ = writeln!(s, "    END_IF;");
    let _ = writeln!(s, "    Busy := FALSE; State := 0; Valve := 0;{disarm}");
    let _ = writeln!(s, "ELSIF Execute AND NOT ExecutePrev AND Busy THEN");
    let _ = writeln!(
        s,
        "    (* a rising edge while a move is under way: stop it and refuse the new one *)"
    );
    let _ = writeln!(
        s,
        "    Busy := FALSE; State := 0; Valve := 0;{disarm} Error := TRUE; ErrorID := 8;"
    );
    let _ = writeln!(s, "ELSIF Execute AND NOT ExecutePrev THEN");
    let _ = writeln!(
        s,
        "    (* a rising edge of Execute: check the move, then start it *)"
    );
    let _ = writeln!(
        s,
        "    Done := FALSE; InPosition := FALSE; CommandAborted := FALSE; Error := FALSE; ErrorID := 0;"
    );
    let _ = writeln!(s, "    Elapsed_s := 0.0; Quiet_s := 0.0;{disarm}");
    let _ = writeln!(s, "    Goal_mm := Target_mm;");
    let _ = writeln!(s, "    Extending := Goal_mm > Position_mm;");
    let _ = writeln!(s, "    ToGo_mm := Goal_mm - Position_mm;");
    let _ = writeln!(s, "    IF ToGo_mm < 0.0 THEN");
    let _ = writeln!(s, "        ToGo_mm := -ToGo_mm;");
    let _ = writeln!(s, "    END_IF;");
    move_checks(s, file);
    let _ = writeln!(s, "    Error := ErrorID <> 0;");
    let _ = writeln!(s, "END_IF;");
    let _ = writeln!(s, "ExecutePrev := Execute;");
    let _ = writeln!(s);
}

/// The speed's magnitude `v`, and the PLCopen reset of the end outputs.
fn speed_and_reset(s: &mut String) {
    // |x| by IF: a call with a positional argument is not read by every parser.
    let _ = writeln!(s, "v := Speed_mm_s;");
    let _ = writeln!(s, "IF v < 0.0 THEN");
    let _ = writeln!(s, "    v := -v;");
    let _ = writeln!(s, "END_IF;");
    let _ = writeln!(
        s,
        "(* PLCopen: the end outputs are reset by the falling edge of Execute, or one call after"
    );
    let _ = writeln!(s, "   they were set when Execute was FALSE already *)");
    let _ = writeln!(s, "IF NOT Execute AND OutputsShown THEN");
    let _ = writeln!(
        s,
        "    Done := FALSE; InPosition := FALSE; CommandAborted := FALSE; Error := FALSE; ErrorID := 0;"
    );
    let _ = writeln!(s, "END_IF;");
}

/// The checks of a new move, each failing one an `ErrorID`; a move that passes them starts.
fn move_checks(s: &mut String, file: &RuleFile) {
    let has = |d| lead_at_rest(file, d).is_some();
    let _ = writeln!(s, "    IF ScanTime_ms > PROVEN_SCAN_TIME_MS THEN");
    let _ = writeln!(s, "        ErrorID := 5;");
    let _ = writeln!(
        s,
        "    ELSIF Goal_mm < MIN_TARGET_MM OR Goal_mm > MAX_TARGET_MM THEN"
    );
    let _ = writeln!(s, "        ErrorID := 2;");
    let _ = writeln!(s, "    ELSIF ToGo_mm <= TOLERANCE_MM THEN");
    let _ = writeln!(s, "        (* already in position: nothing to move *)");
    let _ = writeln!(s, "        Done := TRUE; InPosition := TRUE;");
    for (dir, tag, cond) in [
        (Direction::Extend, "EXT", "Extending"),
        (Direction::Retract, "RET", "NOT Extending"),
    ] {
        if has(dir) {
            let [lo, hi] = file.proven_move(dir).1;
            let (min, max) = if lo == hi {
                ("TARGET_MM", "TARGET_MM")
            } else {
                ("TARGET_MIN_MM", "TARGET_MAX_MM")
            };
            let _ = writeln!(
                s,
                "    ELSIF {cond} AND (Goal_mm < {tag}_{min} - TARGET_MATCH_MM OR Goal_mm > {tag}_{max} + TARGET_MATCH_MM) THEN"
            );
            let _ = writeln!(s, "        ErrorID := 7;");
            let _ = writeln!(s, "    ELSIF {cond} AND ToGo_mm <= {tag}_MIN_MOVE_MM THEN");
            let _ = writeln!(s, "        ErrorID := 3;");
        } else {
            let _ = writeln!(s, "    ELSIF {cond} THEN");
            let _ = writeln!(s, "        ErrorID := 1;");
        }
    }
    let _ = writeln!(s, "    ELSE");
    let _ = writeln!(s, "        Busy := TRUE; State := 1;");
    let _ = writeln!(s, "        IF Extending THEN");
    let _ = writeln!(s, "            Dir := 1;");
    let _ = writeln!(s, "        ELSE");
    let _ = writeln!(s, "            Dir := -1;");
    let _ = writeln!(s, "        END_IF;");
    let _ = writeln!(s, "    END_IF;");
}

/// The lead at `v` from `direction`'s table: an `IF`/`ELSIF` chain over its points, linear
/// between them, the end values beyond.
fn lookup(s: &mut String, file: &RuleFile, direction: Direction, indent: &str) {
    let Some(r) = file.rules.iter().find(|r| r.direction == direction) else {
        let _ = writeln!(
            s,
            "{indent}Lead_mm := 0.0; (* no table: refused at the start *)"
        );
        return;
    };
    let v: Vec<String> = r.speeds_m_s.iter().map(|x| real(x * 1e3)).collect();
    let l: Vec<String> = r.leads_m.iter().map(|x| real(x * 1e3)).collect();
    let n = v.len();
    if n == 1 {
        let _ = writeln!(
            s,
            "{indent}(* {} table: one point, {} mm/s -> {} mm: the lead at every speed *)",
            direction.name(),
            v[0],
            l[0]
        );
        let _ = writeln!(s, "{indent}Lead_mm := {};", l[0]);
        return;
    }
    let _ = writeln!(
        s,
        "{indent}(* {} table, speed (mm/s) -> lead (mm): {} *)",
        direction.name(),
        v.iter()
            .zip(&l)
            .map(|(v, l)| format!("{v} -> {l}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(s, "{indent}IF v <= {} THEN", v[0]);
    let _ = writeln!(s, "{indent}    Lead_mm := {};", l[0]);
    for k in 1..n {
        let _ = writeln!(s, "{indent}ELSIF v <= {} THEN", v[k]);
        let _ = writeln!(
            s,
            "{indent}    Lead_mm := {} + ({} - {}) * (v - {}) / ({} - {});",
            l[k - 1],
            l[k],
            l[k - 1],
            v[k - 1],
            v[k],
            v[k - 1]
        );
    }
    let _ = writeln!(s, "{indent}ELSE");
    let _ = writeln!(s, "{indent}    Lead_mm := {};", l[n - 1]);
    let _ = writeln!(s, "{indent}END_IF;");
}

/// The cyclic part: the distance to go and the lead, the switch-off (scan or compare), the
/// settling and the timeout.
fn cyclic(s: &mut String, file: &RuleFile) {
    let compare = file.controller.switch_by == SwitchBy::Compare;
    let _ = writeln!(s, "IF Busy THEN");
    let _ = writeln!(s, "    Elapsed_s := Elapsed_s + ScanTime_ms * 0.001;");
    let _ = writeln!(s, "    IF Extending THEN");
    let _ = writeln!(s, "        ToGo_mm := Goal_mm - Position_mm;");
    lookup(s, file, Direction::Extend, "        ");
    let _ = writeln!(s, "    ELSE");
    let _ = writeln!(s, "        ToGo_mm := Position_mm - Goal_mm;");
    lookup(s, file, Direction::Retract, "        ");
    let _ = writeln!(s, "    END_IF;");
    if compare {
        s.push_str(COMPARE_SWITCH);
    } else {
        s.push_str(SCAN_SWITCH);
    }
    // The compare output is disarmed wherever the move ends.
    let end = if compare {
        "Busy := FALSE; State := 0; CompareEnable := FALSE;"
    } else {
        "Busy := FALSE; State := 0;"
    };
    s.push_str(&SETTLE.replace("Busy := FALSE; State := 0;", end));
}

/// Scan switching: the valve is centred in the first call where the distance to go is at most
/// the lead.
const SCAN_SWITCH: &str = "    IF State = 1 THEN
        IF ToGo_mm <= Lead_mm THEN
            Valve := 0; State := 3; Quiet_s := 0.0;
        ELSE
            Valve := Dir;
        END_IF;
    END_IF;
";

/// Compare switching: the register is written once, a few scans of travel ahead; the compare
/// output centres the valve at the position, and the block follows when it sees it passed.
const COMPARE_SWITCH: &str = "    IF State = 1 THEN
        Valve := Dir;
        IF ToGo_mm - Lead_mm <= ARM_SCANS * v * ScanTime_ms * 0.001 THEN
            IF Extending THEN
                ComparePosition_mm := Goal_mm - Lead_mm;
            ELSE
                ComparePosition_mm := Goal_mm + Lead_mm;
            END_IF;
            CompareEnable := TRUE; State := 2;
        END_IF;
    END_IF;
    IF State = 2 THEN
        IF (Extending AND Position_mm >= ComparePosition_mm) OR (NOT Extending AND Position_mm <= ComparePosition_mm) THEN
            (* the compare output has centred the valve: follow it *)
            Valve := 0; State := 3; Quiet_s := 0.0;
        ELSE
            Valve := Dir;
        END_IF;
    END_IF;
";

/// Settling (the end of the move) and the timeout, closing the cyclic part.
const SETTLE: &str = "    IF State = 3 THEN
        Valve := 0;
        IF v <= STOP_SPEED_MM_S THEN
            Quiet_s := Quiet_s + ScanTime_ms * 0.001;
        ELSE
            Quiet_s := 0.0;
        END_IF;
        IF Quiet_s >= SETTLE_S THEN
            (* at rest: the move is over *)
            Busy := FALSE; State := 0;
            ToGo_mm := Goal_mm - Position_mm;
            IF ToGo_mm < 0.0 THEN
                ToGo_mm := -ToGo_mm;
            END_IF;
            InPosition := ToGo_mm <= TOLERANCE_MM;
            Done := InPosition;
            IF NOT InPosition THEN
                Error := TRUE; ErrorID := 6;
            END_IF;
        END_IF;
    END_IF;
    IF Busy AND Elapsed_s > MoveTimeout_s THEN
        Valve := 0; Busy := FALSE; State := 0; Error := TRUE; ErrorID := 4;
    END_IF;
ELSE
    Valve := 0;
END_IF;
";
