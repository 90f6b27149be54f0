//! `documentation/index.html`: the model's description and its variable table, generated from
//! the same typed description as the XML.

use crate::{ModelDescription, Unit, VariableKind};
use std::fmt::Write;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn num(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_default()
}

/// Render the variable table. Display-unit values are shown next to SI ones.
pub fn to_html(md: &ModelDescription) -> String {
    let units: Vec<&Unit> = md.unit_definitions.units.iter().collect();
    let disp = |unit: &Option<String>, du: &Option<String>, x: Option<f64>| -> String {
        let (Some(u), Some(d), Some(x)) = (unit, du, x) else {
            return String::new();
        };
        units
            .iter()
            .find(|un| &un.name == u)
            .and_then(|un| un.display_units.iter().find(|dd| &dd.name == d))
            .map(|dd| format!("{} {}", dd.factor * x + dd.offset, esc(d)))
            .unwrap_or_default()
    };
    let mut h = String::new();
    let title = esc(&md.model_name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
         <style>body{{font-family:sans-serif;max-width:75em;margin:2em auto}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #aaa;padding:2px 6px;text-align:left}}\
         th{{background:#eee}}</style>\n</head>\n<body>\n<h1>{title}</h1>\n<p>{}</p>\n",
        esc(md.description.as_deref().unwrap_or(""))
    );
    let _ = writeln!(
        h,
        "<p>FMI {} co-simulation, model identifier <code>{}</code>, version {}, GUID <code>{}</code>.</p>",
        esc(&md.fmi_version),
        esc(&md.co_simulation.model_identifier),
        esc(md.version.as_deref().unwrap_or("")),
        esc(&md.guid)
    );
    if let Some(de) = &md.default_experiment {
        let _ = writeln!(
            h,
            "<p>Default experiment: {} s to {} s, communication step {} s.</p>",
            num(de.start_time),
            num(de.stop_time),
            num(de.step_size)
        );
    }
    for (causality, heading) in [
        ("input", "Inputs"),
        ("output", "Outputs"),
        ("parameter", "Parameters"),
        ("calculatedParameter", "Calculated parameters"),
        ("local", "Local variables"),
    ] {
        let vars: Vec<_> = md
            .model_variables
            .variables
            .iter()
            .filter(|v| serde_plain_causality(v.causality) == causality)
            .collect();
        if vars.is_empty() {
            continue;
        }
        let _ = writeln!(
            h,
            "<h2>{heading}</h2>\n<table>\n<tr><th>name</th><th>type</th><th>variability</th>\
             <th>start</th><th>unit</th><th>start (display)</th><th>min</th><th>max</th><th>description</th></tr>"
        );
        for v in vars {
            let (ty, start, unit, min, max, shown) = match &v.kind {
                VariableKind::Real(r) => (
                    "Real".to_string(),
                    num(r.start),
                    r.unit.clone().unwrap_or_default(),
                    num(r.min),
                    num(r.max),
                    disp(&r.unit, &r.display_unit, r.start),
                ),
                VariableKind::Integer(i) => (
                    "Integer".to_string(),
                    i.start.map(|x| x.to_string()).unwrap_or_default(),
                    String::new(),
                    i.min.map(|x| x.to_string()).unwrap_or_default(),
                    i.max.map(|x| x.to_string()).unwrap_or_default(),
                    String::new(),
                ),
                VariableKind::Boolean(b) => (
                    "Boolean".to_string(),
                    b.start.map(|x| x.to_string()).unwrap_or_default(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                ),
                VariableKind::String(s) => (
                    "String".to_string(),
                    s.start.clone().unwrap_or_default(),
                    String::new(),
                    String::new(),
                    String::new(),
                    String::new(),
                ),
                VariableKind::Enumeration(e) => {
                    let item = md
                        .type_definitions
                        .simple_types
                        .iter()
                        .find(|t| t.name == e.declared_type)
                        .and_then(|t| {
                            t.enumeration
                                .items
                                .iter()
                                .find(|it| Some(it.value) == e.start)
                                .map(|it| it.name.clone())
                        })
                        .unwrap_or_default();
                    let items = md
                        .type_definitions
                        .simple_types
                        .iter()
                        .find(|t| t.name == e.declared_type)
                        .map(|t| {
                            t.enumeration
                                .items
                                .iter()
                                .map(|it| format!("{}={}", it.value, it.name))
                                .collect::<Vec<_>>()
                                .join(", ")
                        })
                        .unwrap_or_default();
                    (
                        format!("Enumeration {}", e.declared_type),
                        format!("{} ({item})", e.start.unwrap_or_default()),
                        String::new(),
                        e.min.map(|x| x.to_string()).unwrap_or_default(),
                        e.max.map(|x| x.to_string()).unwrap_or_default(),
                        items,
                    )
                }
            };
            let _ = writeln!(
                h,
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
                 <td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&v.name),
                esc(&ty),
                serde_plain_variability(v.variability),
                esc(&start),
                esc(&unit),
                shown,
                esc(&min),
                esc(&max),
                esc(v.description.as_deref().unwrap_or(""))
            );
        }
        h.push_str("</table>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}

fn serde_plain_causality(c: crate::Causality) -> &'static str {
    use crate::Causality::*;
    match c {
        Parameter => "parameter",
        CalculatedParameter => "calculatedParameter",
        Input => "input",
        Output => "output",
        Local => "local",
        Independent => "independent",
    }
}

fn serde_plain_variability(v: crate::Variability) -> &'static str {
    use crate::Variability::*;
    match v {
        Constant => "constant",
        Fixed => "fixed",
        Tunable => "tunable",
        Discrete => "discrete",
        Continuous => "continuous",
    }
}
