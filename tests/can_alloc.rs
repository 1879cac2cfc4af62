//! The gateway's hot path allocates nothing: frame decode, supervision, mapping, the law's step
//! and the torque frame's encoding, counted by the counting allocator of tests/common.

use wmr::can::Frame;
use wmr::can::gateway::{FeedbackMap, GatewayCore, TxFrames};
use wmr::can::log::{Direction, LogWriter};
use wmr::can::protocol::Plan;
use wmr::config::Scenario;
use wmr::laws::{AnyLaw, LawKind};

mod common;
use common::allocations;

#[test]
fn decode_supervise_step_encode_and_log_make_no_allocation() {
    let sc = Scenario::load(std::path::Path::new("scenarios/circle.toml")).unwrap();
    let plan = Plan::wmr();
    let map = FeedbackMap::new(&plan).unwrap();
    for kind in LawKind::ALL {
        let law = AnyLaw::new(kind, &sc.laws, &sc.nominal_robot(), 0.001).unwrap();
        let mut core = GatewayCore::new(plan.clone(), law, sc.target, 3000).unwrap();
        let mut plant = sc.plant();
        let frames: Vec<Vec<Frame>> = (0..2000u64)
            .map(|k| {
                let vals = map.sensor_values(&plan, &plant.measure());
                plant.step(0.001, &nalgebra::Vector2::new(1.0, 1.0));
                let msgs = map.sensor_messages();
                [2usize, 3, 1, 0]
                    .iter()
                    .map(|&i| {
                        plan.messages[msgs[i]]
                            .encode(&vals[i], (k & 0xF) as u8)
                            .unwrap()
                    })
                    .collect()
            })
            .collect();
        let path = std::env::temp_dir().join(format!("wmr-alloc-{}-{kind}", std::process::id()));
        let mut log = LogWriter::create(&path, "vcan0").unwrap();
        let mut out = TxFrames::default();
        let before = allocations();
        for (k, fs) in frames.iter().enumerate() {
            let t = 1_000_000 + k as u64 * 1000;
            out.clear();
            core.on_tick(t, &mut out);
            for f in fs {
                log.frame(t, f, Direction::Rx).unwrap();
                core.on_frame(t + 50, f, &mut out);
            }
            for f in out.as_slice() {
                log.frame(t + 60, f, Direction::Tx).unwrap();
            }
        }
        let n = allocations() - before;
        assert!(core.steps_run > 1900, "{kind}: {} steps", core.steps_run);
        assert_eq!(n, 0, "{kind}: {n} allocations in 2000 cycles");
        drop(log);
        std::fs::remove_file(path).ok();
    }
}
