//! The rehearsal's item: one robot heard over the radio, ready to fly, from its
//! `/<name>/status` (Crazyswarm2's `crazyflie_interfaces/Status`, which the server gets
//! from the Crazyflie over the Crazyradio) with the drone powered on the floor, before
//! any command is sent (`docs/lab.md`, the rehearsal).

use brswarm_bridge::RobotProbe;

/// Supervisor bits of `crazyflie_interfaces/Status` (`supervisor.info`): can fly,
/// tumbled, locked.
pub const CAN_FLY: u16 = 8;
pub const IS_TUMBLED: u16 = 32;
pub const IS_LOCKED: u16 = 64;

/// The radio item of one robot, from its `/<name>/status` (the rehearsal: the drone on
/// the floor, powered, heard over the radio): a status came, the battery is at least
/// `battery_start_v` (V), the firmware is on battery power, the supervisor says it can
/// fly and it is neither tumbled nor locked.
pub fn radio(r: &RobotProbe, waited_s: f64, battery_start_v: f64) -> Result<String, String> {
    let Some(s) = r.status else {
        return Err(format!(
            "no /{}/status in {waited_s:.1} s: is it switched on, in range of the Crazyradio, and does the server \
             publish its status (firmware_logging with the status topic in its crazyflies.yaml, docs/lab.md)?",
            r.name
        ));
    };
    let mut wrong = Vec::new();
    if s.supervisor_info & IS_LOCKED != 0 {
        wrong.push("locked by its supervisor (a crash or an emergency stop: reboot it)".to_string());
    }
    if s.supervisor_info & IS_TUMBLED != 0 {
        wrong.push("tumbled (upside down?)".to_string());
    }
    match s.pm_state {
        0 => {}
        1 | 2 => wrong.push(format!("on its charger (pm_state {})", s.pm_state)),
        3 => wrong.push("in low power (pm_state 3)".to_string()),
        n => wrong.push(format!("power state {n} (4: shutting down)")),
    }
    if s.battery_v < battery_start_v {
        wrong.push(format!(
            "battery {:.2} V < safety.battery_start_v = {battery_start_v} V: charge or swap it",
            s.battery_v
        ));
    }
    if s.supervisor_info & CAN_FLY == 0 && s.supervisor_info & (IS_LOCKED | IS_TUMBLED) == 0 {
        wrong.push(format!("its supervisor says it cannot fly (supervisor_info {:#09b})", s.supervisor_info));
    }
    if !wrong.is_empty() {
        return Err(wrong.join("; "));
    }
    Ok(format!(
        "battery {:.2} V (>= {battery_start_v} V), RSSI {}, latency {} ms, can fly; {} status{} in {:.1} s",
        s.battery_v,
        s.rssi,
        s.latency_ms,
        s.count,
        if s.count == 1 { "" } else { "es" },
        s.received_s
    ))
}

#[cfg(test)]
mod tests {
    use brswarm_bridge::RobotStatus;

    use super::*;

    /// A ready drone's status: 4.1 V on battery, can be armed, armed, auto-arm, can fly.
    fn ready() -> RobotStatus {
        RobotStatus {
            battery_v: 4.1,
            pm_state: 0,
            rssi: 40,
            supervisor_info: 0b1111,
            latency_ms: 12,
            received_s: 1.0,
            count: 2,
        }
    }

    fn probe(status: Option<RobotStatus>) -> RobotProbe {
        RobotProbe { name: "cf2".into(), missing: Vec::new(), status }
    }

    #[test]
    fn a_ready_drone_passes_with_its_figures() {
        let line = radio(&probe(Some(ready())), 3.0, 3.8).expect("ready");
        assert_eq!(line, "battery 4.10 V (>= 3.8 V), RSSI 40, latency 12 ms, can fly; 2 statuses in 1.0 s");
    }

    #[test]
    fn each_reason_not_to_fly_is_named() {
        let with = |f: &dyn Fn(&mut RobotStatus)| {
            let mut s = ready();
            f(&mut s);
            radio(&probe(Some(s)), 3.0, 3.8).expect_err("must fail")
        };
        assert!(radio(&probe(None), 3.0, 3.8).expect_err("silent").starts_with("no /cf2/status in 3.0 s"));
        assert_eq!(with(&|s| s.battery_v = 3.79), "battery 3.79 V < safety.battery_start_v = 3.8 V: charge or swap it");
        assert!(with(&|s| s.supervisor_info = 4 | IS_LOCKED).starts_with("locked by its supervisor"));
        assert_eq!(with(&|s| s.supervisor_info |= IS_TUMBLED), "tumbled (upside down?)");
        assert_eq!(with(&|s| s.pm_state = 1), "on its charger (pm_state 1)");
        assert_eq!(with(&|s| s.pm_state = 3), "in low power (pm_state 3)");
        assert!(with(&|s| s.supervisor_info = 0b0111).starts_with("its supervisor says it cannot fly"));
        // several at once: all of them
        let both = with(&|s| {
            s.battery_v = 3.5;
            s.pm_state = 2;
        });
        assert_eq!(
            both,
            "on its charger (pm_state 2); battery 3.50 V < safety.battery_start_v = 3.8 V: charge or swap it"
        );
        // exactly at the threshold passes
        assert!(radio(&probe(Some(RobotStatus { battery_v: 3.8, ..ready() })), 3.0, 3.8).is_ok());
    }
}
