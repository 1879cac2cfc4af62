//! A serialized FMU state that is damaged, or whose scenario no file could give, is refused
//! (or restored as it was saved) without a panic; a good one restores.

use wmr::config::Scenario;
use wmr::fmi::instance::{self as fmu, Mode, Model, Slot};

fn saved(core: bool) -> Vec<u8> {
    let sc = Scenario::builtin_circle();
    let mut slot: Slot<fmu::Controller> = Slot::new(Some(&sc));
    if core {
        slot.core().unwrap();
    }
    slot.serialize(Mode::Step).unwrap()
}

/// `bytes` with its trailing CRC-32 recomputed (a state edited on purpose, not damaged).
fn resealed(mut bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
    bytes
}

#[test]
fn every_single_bit_flip_is_refused_as_damage() {
    let good = saved(true);
    assert!(Slot::<fmu::Controller>::deserialize(&good).is_ok());
    let mut refused = 0;
    for byte in 0..good.len() {
        for bit in 0..8 {
            let mut bad = good.clone();
            bad[byte] ^= 1 << bit;
            let e = Slot::<fmu::Controller>::deserialize(&bad)
                .err()
                .expect("refused");
            // The header's first fields are checked before the checksum (a clearer message).
            let m = e.message;
            assert!(
                m.contains("damaged") || m.contains("magic") || m.contains("format version"),
                "byte {byte} bit {bit}: {m}"
            );
            refused += 1;
        }
    }
    assert_eq!(refused, good.len() * 8);
}

#[test]
fn a_scenario_no_file_gives_restores_before_initialization_and_is_refused_with_a_core() {
    // mass_kg = 12.0 → -2.0 (same length): a value only exitInitialization refuses.
    let edit = |bytes: Vec<u8>| {
        let text = b"mass_kg = 12.0";
        let at = bytes
            .windows(text.len())
            .position(|w| w == text)
            .expect("the scenario's mass in the state");
        let mut b = bytes;
        b[at..at + text.len()].copy_from_slice(b"mass_kg = -2.0");
        resealed(b)
    };
    // Without a running core it restores as it was (exitInitialization refuses it then).
    let (mut slot, _) = Slot::<fmu::Controller>::deserialize(&edit(saved(false))).unwrap();
    let e = slot
        .core()
        .err()
        .expect("an invalid scenario does not build");
    assert!(e.message.contains("mass"), "{}", e.message);
    // With one it is refused, naming the field.
    let e = Slot::<fmu::Controller>::deserialize(&edit(saved(true)))
        .err()
        .expect("refused");
    assert!(e.message.contains("mass"), "{}", e.message);
}

#[test]
fn a_step_that_cannot_advance_time_is_refused() {
    let sc = Scenario::builtin_circle();
    for (start, refused) in [(1e22, true), (1e13, true), (1e6, false), (0.0, false)] {
        let mut slot: Slot<fmu::Robot> = Slot::new(Some(&sc));
        slot.start_time = start;
        let t = slot.core().unwrap().time();
        assert_eq!(t, start);
        let r = slot.do_step(t, 1e-3);
        assert_eq!(
            r.is_err(),
            refused,
            "start {start}: {:?}",
            r.err().map(|e| e.message)
        );
        if refused {
            // Nothing changed: the same call is refused again, the time has not moved.
            assert_eq!(slot.core().unwrap().time(), start);
            assert!(slot.do_step(t, 1e-3).is_err());
        } else {
            assert!(slot.core().unwrap().time() > start);
        }
    }
}

#[test]
fn messages_show_numbers_as_given_or_shortest() {
    use wmr::fmi::variables::Type;
    let sc = Scenario::builtin_circle();
    let mut slot: Slot<fmu::Controller> = Slot::new(Some(&sc));
    let law = fmu::Controller::table()
        .iter()
        .find(|v| v.name == "law")
        .expect("a `law` parameter");
    let e = slot
        .set_integer(
            law.vr,
            1 << 40,
            Mode::Instantiated,
            Type::Enumeration,
            false,
        )
        .expect_err("beyond its range");
    assert!(e.message.contains("`law` = 1099511627776"), "{}", e.message);
    let e = wmr::laws::StepError::Torque {
        t_s: 1e22,
        torque_nm: nalgebra::Vector2::new(f64::NAN, 1e300),
    }
    .to_string();
    assert_eq!(
        e,
        "the law's torque is not finite (NaN, 1e300) at t = 1e22 s"
    );
}
