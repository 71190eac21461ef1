//! `--format json`: the tuned parameters and the derived constants of the update (a
//! filter: its design) as a JSON document of version [`crate::EXPORT_VERSION`].

use std::collections::BTreeMap;

use serde_json::{Map, Value};
use sim::differentiator::filters::Realisation;

use super::Exporter;
use crate::controller::{code, kinds, ControllerSet, FIELDS};
use crate::filter::{arrays, FilterSet};
use crate::{ExportSet, EXPORT_VERSION};

/// The JSON format.
pub(crate) struct Json;

fn pretty(v: Value) -> String {
    serde_json::to_string_pretty(&v).expect("a JSON value serialises") + "\n"
}

impl Exporter for Json {
    fn name(&self) -> &'static str {
        "json"
    }

    fn title(&self) -> &'static str {
        "The tuned parameters and the derived constants of the update as JSON"
    }

    fn differentiator(&self, set: &ExportSet) -> String {
        let params: BTreeMap<&str, f64> = set.params.iter().copied().collect();
        let constants: Map<String, Value> = set
            .law
            .constants()
            .into_iter()
            .map(|(n, v)| (n.to_string(), v.into()))
            .collect();
        pretty(serde_json::json!({
            "schema_version": EXPORT_VERSION,
            "name": set.name,
            "method": set.kind,
            "parameters": params,
            "sample_period_s": set.ts,
            "scheme": set.scheme_name(),
            "update_constants": constants,
            "source": {
                "record_schema_version": set.schema_version,
                "tool_version": set.tool_version,
            },
        }))
    }

    fn controller(&self, set: &ControllerSet) -> String {
        let params: Map<String, Value> = set
            .params
            .iter()
            .map(|p| (p.path.clone(), p.value.into()))
            .collect();
        let units: Map<String, Value> = set
            .params
            .iter()
            .map(|p| (p.path.clone(), p.unit.clone().into()))
            .collect();
        let constants: Map<String, Value> = code::code(set)
            .constants
            .into_iter()
            .map(|c| (c.name.to_string(), c.value.into()))
            .collect();
        let [tracking, law, observer] = kinds(&set.controller);
        pretty(serde_json::json!({
            "schema_version": EXPORT_VERSION,
            "name": set.name,
            "set": "controller",
            "method": set.kind,
            "label": set.label,
            "blocks": { "tracking": tracking, "law": law, "observer": observer },
            "parameters": params,
            "units": units,
            "b0_from": set.b0_from,
            "sample_period_s": set.ts,
            "sample_period_from": set.ts_from,
            "scheme": set.scheme.name(),
            "scheme_from": set.scheme_from,
            "state": FIELDS,
            "update_constants": constants,
            "source": {
                "record_schema_version": set.schema_version,
                "tool_version": set.tool_version,
            },
        }))
    }

    fn filter(&self, set: &FilterSet) -> String {
        let params: BTreeMap<&str, f64> = set.params.iter().copied().collect();
        let design: Map<String, Value> = arrays(&set.filter)
            .into_iter()
            .map(|(n, v)| (n.to_string(), v.into()))
            .collect();
        pretty(serde_json::json!({
            "schema_version": EXPORT_VERSION,
            "name": set.name,
            "method": set.kind,
            "parameters": params,
            "sample_period_s": set.filter.ts,
            "scheme": "discrete",
            "realisation": match set.filter.realisation {
                Realisation::Fir { .. } => "fir",
                Realisation::StateSpace(_) => "state_space",
            },
            "latency_samples": set.filter.latency_samples,
            "design": design,
            "source": {
                "record_schema_version": set.schema_version,
                "tool_version": set.tool_version,
            },
        }))
    }
}
