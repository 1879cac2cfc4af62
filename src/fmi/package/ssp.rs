//! `WmrClosedLoop.ssp` (SSP 1.0): the two FMI 2.0 FMUs, their connections (each robot output
//! to the controller input of the same name, the torques back) and the scenario's parameters,
//! one SSV per component, with a fixed-step experiment of the control period.

use std::fmt::Write as _;

use super::zip;
use crate::fmi::instance::{Controller, Model, Robot};
use crate::fmi::variables::{Causality, ScenarioConfig, Start, Type, Var};
use crate::fmi::xml::{Generated, esc, rows};

/// The archive's name.
pub const SSP_NAME: &str = "WmrClosedLoop.ssp";

/// The component names in the SSD.
const CONTROLLER: &str = "controller";
const ROBOT: &str = "robot";

/// The SSP of the closed loop around the FMI 2.0 FMUs `controller_fmu` and `robot_fmu`.
pub(super) fn ssp(controller_fmu: &[u8], robot_fmu: &[u8], generated: &Generated) -> Vec<u8> {
    let sc = generated.config::<Controller>();
    let sc = sc.scenario();
    zip(&[
        (
            "SystemStructure.ssd".into(),
            ssd(generated, sc.duration_s, sc.control_period_s).into_bytes(),
        ),
        (
            format!("resources/{}.fmu", Controller::KIND.name()),
            controller_fmu.to_vec(),
        ),
        (
            format!("resources/{}.fmu", Robot::KIND.name()),
            robot_fmu.to_vec(),
        ),
        (
            format!("resources/{CONTROLLER}.ssv"),
            ssv::<Controller>(generated).into_bytes(),
        ),
        (
            format!("resources/{ROBOT}.ssv"),
            ssv::<Robot>(generated).into_bytes(),
        ),
    ])
}

/// The connections, (start element, connector, end element, connector): what one model
/// outputs and the other takes as an input of the same name.
fn connections() -> Vec<(&'static str, &'static str, &'static str, &'static str)> {
    fn feeds<A, B>(from: &[Var<A>], to: &[Var<B>]) -> Vec<&'static str> {
        from.iter()
            .filter(|o| o.causality == Causality::Output)
            .filter(|o| {
                to.iter()
                    .any(|i| i.causality == Causality::Input && i.name == o.name)
            })
            .map(|o| o.name)
            .collect()
    }
    let up = feeds(Robot::table(), Controller::table());
    let down = feeds(Controller::table(), Robot::table());
    up.into_iter()
        .map(|n| (ROBOT, n, CONTROLLER, n))
        .chain(down.into_iter().map(|n| (CONTROLLER, n, ROBOT, n)))
        .collect()
}

fn connectors<C>(out: &mut String, component: &str, table: &[Var<C>]) {
    out.push_str("        <ssd:Connectors>\n");
    for (start, c, end, _) in connections() {
        let kind = if start == component {
            "output"
        } else if end == component {
            "input"
        } else {
            continue;
        };
        let unit = table
            .iter()
            .find(|v| v.name == c)
            .and_then(|v| v.unit)
            .map(|u| format!(" unit=\"{}\"", esc(u)))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "          <ssd:Connector name=\"{c}\" kind=\"{kind}\"><ssc:Real{unit}/></ssd:Connector>"
        );
    }
    out.push_str("        </ssd:Connectors>\n");
}

/// One `ssd:Component`: the FMU in resources/, its connectors, its SSV.
fn component<M: Model>(out: &mut String, name: &str) {
    let _ = writeln!(
        out,
        "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">",
        M::KIND.name()
    );
    connectors(out, name, M::table());
    let _ = writeln!(
        out,
        "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding type=\"application/x-ssp-parameter-set\" source=\"resources/{name}.ssv\"/>\n        </ssd:ParameterBindings>\n      </ssd:Component>"
    );
}

fn ssd(generated: &Generated, stop_s: f64, step_s: f64) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssd:SystemStructureDescription \
         xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\" ",
    );
    let _ = writeln!(
        out,
        "version=\"1.0\" name=\"WmrClosedLoop\" generationTool=\"wmr {}\" generationDateAndTime=\"{}\">",
        env!("CARGO_PKG_VERSION"),
        generated.date_time()
    );
    out.push_str(
        "  <ssd:System name=\"WmrClosedLoop\" description=\"WmrController and WmrRobot in a closed loop: the robot's sensor readings to the controller, its wheel torques back\">\n    <ssd:Elements>\n",
    );
    component::<Controller>(&mut out, CONTROLLER);
    component::<Robot>(&mut out, ROBOT);
    out.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (s, sc, e, ec) in connections() {
        let _ = writeln!(
            out,
            "      <ssd:Connection startElement=\"{s}\" startConnector=\"{sc}\" endElement=\"{e}\" endConnector=\"{ec}\"/>"
        );
    }
    let _ = write!(
        out,
        "    </ssd:Connections>\n  </ssd:System>\n  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{stop_s:?}\">\n    <ssd:Annotations>\n      <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{step_s:?}\"/></osp:Algorithm>\n      </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n"
    );
    out
}

/// A component's parameters with the default configuration's values (the FMU's start values:
/// the built-in circle, or the baked scenario), the scenario file first.
fn ssv<M: Model>(generated: &Generated) -> String {
    let mut out = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{}\">\n  <ssv:Parameters>\n",
        esc(&generated.config::<M>().scenario().name)
    );
    let mut params: Vec<_> = rows::<M>(generated)
        .into_iter()
        .filter(|(v, _)| v.causality == Causality::Parameter)
        .collect();
    params.sort_by_key(|(v, _)| v.ty() != Type::String);
    for (v, start) in params {
        let value = match start {
            Some(Start::Real(x)) => {
                let unit = v
                    .unit
                    .map(|u| format!(" unit=\"{}\"", esc(u)))
                    .unwrap_or_default();
                format!("<ssv:Real value=\"{x:?}\"{unit}/>")
            }
            Some(Start::Integer(i)) => format!("<ssv:Integer value=\"{i}\"/>"),
            Some(Start::Boolean(b)) => format!("<ssv:Boolean value=\"{b}\"/>"),
            Some(Start::String(s)) => format!("<ssv:String value=\"{}\"/>", esc(&s)),
            None => continue,
        };
        let _ = writeln!(
            out,
            "    <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>",
            esc(v.name)
        );
    }
    out.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    out
}
