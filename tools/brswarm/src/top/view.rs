//! Drawing a [`TopState`] with ratatui: a header of run-wide figures, the processes, the
//! agents, and (for `launch --monitor`) the launcher's last messages.

use ratatui::Frame;
use ratatui::backend::TestBackend;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Row, Table};

use brswarm_msgs::SafetyState;

use super::TopState;

/// Lines of the header block (4 lines of text and its border).
const HEADER_HEIGHT: u16 = 6;

fn bold() -> Style {
    Style::default().add_modifier(Modifier::BOLD)
}

fn state_style(state: &str) -> Style {
    match state {
        "ok" | "up" => Style::default().fg(Color::Green),
        "silent" | "stopped" | "dead" | "zombie" => Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
        _ => Style::default().fg(Color::DarkGray),
    }
}

fn safety_style(state: Option<SafetyState>) -> Style {
    match state {
        Some(SafetyState::Flying) => Style::default().fg(Color::Green),
        Some(SafetyState::Hold) => Style::default().fg(Color::Yellow),
        Some(SafetyState::Landing | SafetyState::Landed) => Style::default().fg(Color::Cyan),
        Some(SafetyState::Emergency) => Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
        None => Style::default(),
    }
}

fn or_dash<T>(v: Option<T>, f: impl FnOnce(T) -> String) -> String {
    v.map_or_else(|| "-".to_string(), f)
}

/// The header's four lines: run, cycle, timing and IBR, mocap/setpoints/safety.
fn header_lines(state: &TopState, now_ns: u64, hint: &str) -> Vec<Line<'static>> {
    let info = &state.info;
    let mut lines = vec![Line::from(vec![
        Span::styled(format!("run {}", info.run_id), bold()),
        Span::raw(format!(
            " · {} agents · {:.0} Hz · backend {} · mocap {} · {hint}",
            info.names.len(),
            info.cycle_hz,
            info.backend,
            info.mocap_source
        )),
    ])];
    lines.push(Line::from(match state.status_line() {
        Some(s) => s,
        None if state.messages() == 0 => "no message from the run yet (is it running? brswarm top RUN_ID)".into(),
        None => "waiting for the first plan".into(),
    }));
    lines.push(Line::from(match state.cycle_stats() {
        Some(s) => format!(
            "cycle time p50 {:.1} ms  p99 {:.1} ms  budget {:.0} ms ({:.0} %, last {} cycles) · IBR {:.1} it/cycle, converged {:.0} %, cut {:.0} % · deadline misses {} · late replies {}",
            s.p50_ms,
            s.p99_ms,
            s.budget_ms,
            if s.budget_ms > 0.0 { 100.0 * s.p99_ms / s.budget_ms } else { 0.0 },
            s.cycles,
            s.iterations_mean,
            100.0 * s.converged,
            100.0 * s.cut,
            or_dash(state.coordinator_misses(), |m| m.to_string()),
            state.late_replies(),
        ),
        None => format!("cycle time - (budget {:.0} ms)", info.budget_ms),
    }));
    let safety: Vec<String> = state.safety_counts().iter().map(|(s, n)| format!("{} {n}", s.as_str())).collect();
    let max_age_ms = (0..info.names.len()).filter_map(|i| state.pose_age(i, now_ns)).map(|(a, _)| a).max();
    lines.push(Line::from(format!(
        "mocap {:.0} Hz, stale {}/{}, oldest pose {} · setpoints {:.0} Hz of {:.0}, {} sent · safety {}",
        state.mocap_hz(now_ns),
        or_dash(state.stale_poses(), |n| n.to_string()),
        info.names.len(),
        or_dash(max_age_ms, |a| format!("{:.0} ms", a as f64 * 1e-6)),
        state.setpoint_hz(now_ns),
        info.setpoint_hz,
        or_dash(state.setpoints_sent(), |n| n.to_string()),
        if safety.is_empty() { "-".to_string() } else { safety.join(", ") },
    )));
    lines
}

fn process_table(state: &TopState, now_ns: u64) -> Table<'static> {
    let rows: Vec<Row> = state
        .processes()
        .into_iter()
        .map(|p| {
            let st = p.state(now_ns);
            Row::new(vec![
                Span::raw(p.name.clone()),
                Span::raw(p.pid.to_string()),
                Span::styled(st, state_style(st)),
                Span::raw(or_dash(p.beat_age_ns(now_ns), |a| format!("{:.1} s", a as f64 * 1e-9))),
                Span::raw(or_dash(p.proc.as_ref().and_then(|s| s.cpu_pct), |c| format!("{c:.0}"))),
                Span::raw(or_dash(p.proc.as_ref().and_then(|s| s.core), |c| c.to_string())),
                Span::raw(p.proc.as_ref().map_or_else(|| "-".into(), |s| s.cpus.clone())),
                Span::raw(p.deadline_misses.to_string()),
                Span::raw(p.errors.to_string()),
                Span::raw(p.message.clone()),
            ])
        })
        .collect();
    let widths = [
        Constraint::Length(14),
        Constraint::Length(8),
        Constraint::Length(7),
        Constraint::Length(7),
        Constraint::Length(5),
        Constraint::Length(5),
        Constraint::Length(6),
        Constraint::Length(7),
        Constraint::Length(7),
        Constraint::Fill(1),
    ];
    Table::new(rows, widths)
        .header(
            Row::new(["process", "pid", "state", "beat", "CPU%", "core", "cpus", "misses", "errors", "status"])
                .style(bold()),
        )
        .block(Block::bordered().title(" processes "))
}

fn agent_table(state: &TopState, now_ns: u64) -> Table<'static> {
    let report = state.safety();
    let rows: Vec<Row> = (0..state.info.names.len().max(state.agents().len()))
        .map(|i| {
            let name = state.info.names.get(i).cloned().unwrap_or_else(|| format!("agent {i}"));
            let a = state.agents().get(i).cloned().unwrap_or_default();
            let s = a.strategy;
            let safety = report.filter(|r| i < r.agent_count()).and_then(|r| r.state(i).ok());
            let reason = report.filter(|r| i < r.agent_count()).and_then(|r| r.reason(i).ok());
            let pose = state.pose_age(i, now_ns);
            Row::new(vec![
                Span::raw(i.to_string()),
                Span::raw(name),
                Span::raw(or_dash(s, |s| format!("{:.3}", s.beta))),
                Span::raw(or_dash(s, |s| s.samples.to_string())),
                Span::raw(or_dash(s, |s| format!("{:.0}", s.ess))),
                Span::raw(or_dash(s, |s| format!("{:.2}", s.kl_bits))),
                Span::raw(or_dash(s, |s| format!("{:.1}", f64::from(s.compute_us) / 1e3))),
                Span::raw(a.late_replies.to_string()),
                Span::raw(or_dash(a.status, |s| s.as_str().to_string())),
                Span::styled(or_dash(safety, |s| s.as_str().to_string()), safety_style(safety)),
                Span::raw(or_dash(reason, |r| r.as_str().to_string())),
                Span::raw(or_dash(report.filter(|r| i < r.agent_count()), |r| r.separation_brakes[i].to_string())),
                // the battery as its last status said (Crazyswarm2; none from the sim)
                Span::raw(or_dash(report.filter(|r| i < r.agent_count() && r.battery_v[i] > 0.0), |r| {
                    format!("{:.2}", r.battery_v[i])
                })),
                Span::raw(or_dash(state.goal_distance_m(i), |d| format!("{d:.2}"))),
                Span::raw(or_dash(pose, |(age, stale)| {
                    format!("{:.0}{}", age as f64 * 1e-6, if stale { " stale" } else { "" })
                })),
            ])
        })
        .collect();
    let widths = [
        Constraint::Length(3),
        Constraint::Length(8),
        Constraint::Length(6),
        Constraint::Length(8),
        Constraint::Length(8),
        Constraint::Length(7),
        Constraint::Length(8),
        Constraint::Length(5),
        Constraint::Length(7),
        Constraint::Length(9),
        Constraint::Length(14),
        Constraint::Length(6),
        Constraint::Length(6),
        Constraint::Length(7),
        Constraint::Fill(1),
    ];
    Table::new(rows, widths)
        .header(
            Row::new([
                "#", "agent", "β", "N", "ESS", "KL bits", "BR ms", "late", "planner", "safety", "reason", "brakes",
                "batt V", "goal m", "pose ms",
            ])
            .style(bold()),
        )
        .block(Block::bordered().title(" agents "))
}

/// Draws `state` at `now_ns` over the whole frame; `log` (the launcher's messages in
/// `launch --monitor`) gets the rows left at the bottom, newest last; `hint` says how
/// to leave (e.g. `q quits`).
pub fn render(frame: &mut Frame, state: &TopState, now_ns: u64, log: &[String], hint: &str) {
    let area = frame.area();
    let processes = state.processes().len() as u16 + 3;
    let agents = state.info.names.len().max(state.agents().len()) as u16 + 3;
    let [header, procs, agents_area, rest] = Layout::vertical([
        Constraint::Length(HEADER_HEIGHT),
        Constraint::Length(processes),
        Constraint::Length(agents),
        Constraint::Min(0),
    ])
    .areas(area);
    frame.render_widget(
        Paragraph::new(header_lines(state, now_ns, hint)).block(Block::bordered().title(" brswarm top ")),
        header,
    );
    frame.render_widget(process_table(state, now_ns), procs);
    frame.render_widget(agent_table(state, now_ns), agents_area);
    if !log.is_empty() && rest.height > 2 {
        let shown = usize::from(rest.height - 2);
        let lines: Vec<Line> = log[log.len().saturating_sub(shown)..].iter().map(|l| Line::raw(l.clone())).collect();
        frame.render_widget(Paragraph::new(lines).block(Block::bordered().title(" launcher ")), rest);
    }
}

/// The frame [`render`] draws on a `width` × `height` terminal, as text (one line per
/// row, trailing blanks cut): `brswarm top --once`, and what the tests read.
pub fn frame_text(state: &TopState, now_ns: u64, width: u16, height: u16, log: &[String], hint: &str) -> String {
    let mut terminal = ratatui::Terminal::new(TestBackend::new(width, height)).expect("a test backend never fails");
    terminal.draw(|f| render(f, state, now_ns, log, hint)).expect("a test backend never fails");
    let buffer = terminal.backend().buffer();
    let area: Rect = buffer.area;
    let mut out = String::new();
    for y in 0..area.height {
        let mut line = String::new();
        for x in 0..area.width {
            line.push_str(buffer[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}
