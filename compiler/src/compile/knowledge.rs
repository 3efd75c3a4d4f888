//! Household domain knowledge, embedded from `domains/` and parsed once:
//! the PDDL action-schema templates, the label → category table and the Q5
//! skill mapping.

use std::sync::OnceLock;

use indexmap::IndexMap;
use serde::Deserialize;

use super::trace::ObjectType;
use crate::pddl::{self, Action, Domain};

pub use momagraph_household::Skill;

/// A template file: its name (the file stem) and its text.
const TEMPLATES: &[(&str, &str)] = &[
    ("base", include_str!("../../../domains/templates/base.pddl")),
    (
        "grasp",
        include_str!("../../../domains/templates/grasp.pddl"),
    ),
    (
        "control",
        include_str!("../../../domains/templates/control.pddl"),
    ),
    (
        "open_or_close",
        include_str!("../../../domains/templates/open_or_close.pddl"),
    ),
    (
        "power_by",
        include_str!("../../../domains/templates/power_by.pddl"),
    ),
    (
        "activate",
        include_str!("../../../domains/templates/activate.pddl"),
    ),
    (
        "adjust",
        include_str!("../../../domains/templates/adjust.pddl"),
    ),
    (
        "pair_with",
        include_str!("../../../domains/templates/pair_with.pddl"),
    ),
];

const CATEGORIES: &str = include_str!("../../../domains/categories.json");
const SKILLS: &str = include_str!("../../../domains/skills.json");

/// One category of the table.
#[derive(Debug, Clone, Deserialize)]
pub struct CategoryInfo {
    /// The PDDL type its nodes get.
    #[serde(rename = "type")]
    pub pddl_type: ObjectType,
    /// What the category covers.
    pub doc: String,
}

/// The label → category table (`domains/categories.json`).
#[derive(Debug, Clone, Deserialize)]
pub struct CategoryTable {
    /// Which type wins when a label has several categories.
    pub type_precedence: Vec<ObjectType>,
    /// Canonical labels that win over the head noun of a compound label
    /// when they come before it ("drain stopper button" → stopper).
    #[serde(default)]
    pub overriding: Vec<String>,
    /// Category name → info.
    pub categories: IndexMap<String, CategoryInfo>,
    /// Canonical label → categories.
    pub labels: IndexMap<String, Vec<String>>,
    /// Other spelling → canonical label.
    pub synonyms: IndexMap<String, String>,
}

/// One entry of the skill mapping (`domains/skills.json`).
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
pub struct SkillSpec {
    /// The Q5 primitive skill.
    pub skill: Skill,
    /// The parameter (without `?`) naming the affected node.
    pub target: Option<String>,
    /// The parameter naming the node the hand touches.
    pub part: Option<String>,
    /// The parameter whose box pose the skill moves to.
    pub pose: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
struct SkillFile {
    skills: Vec<Skill>,
    actions: IndexMap<String, SkillSpec>,
}

/// All embedded knowledge, parsed.
#[derive(Debug)]
pub struct Knowledge {
    /// Template name → parsed template domain.
    pub templates: IndexMap<&'static str, Domain>,
    /// The category table.
    pub categories: CategoryTable,
    /// The primitive skills.
    pub skills: Vec<Skill>,
    /// Action schema name → skill.
    pub skill_map: IndexMap<String, SkillSpec>,
}

/// Embedded knowledge that does not parse (a build defect, reported once).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("embedded domain knowledge {file} is broken: {message}")]
pub struct KnowledgeError {
    /// The file under `domains/`.
    pub file: String,
    /// What is wrong.
    pub message: String,
}

impl Knowledge {
    /// The parsed knowledge (parsed on first use).
    pub fn get() -> Result<&'static Knowledge, KnowledgeError> {
        static CELL: OnceLock<Result<Knowledge, KnowledgeError>> = OnceLock::new();
        CELL.get_or_init(Knowledge::load)
            .as_ref()
            .map_err(Clone::clone)
    }

    fn load() -> Result<Knowledge, KnowledgeError> {
        let mut templates = IndexMap::new();
        for (name, text) in TEMPLATES {
            let d = pddl::parse_domain(text).map_err(|e| KnowledgeError {
                file: format!("templates/{name}.pddl"),
                message: e.to_string(),
            })?;
            templates.insert(*name, d);
        }
        let categories: CategoryTable =
            serde_json::from_str(CATEGORIES).map_err(|e| KnowledgeError {
                file: "categories.json".into(),
                message: e.to_string(),
            })?;
        for (label, cats) in &categories.labels {
            for c in cats {
                if !categories.categories.contains_key(c) {
                    return Err(KnowledgeError {
                        file: "categories.json".into(),
                        message: format!("label {label:?} names unknown category {c:?}"),
                    });
                }
            }
        }
        for (syn, canon) in &categories.synonyms {
            if !categories.labels.contains_key(canon) {
                return Err(KnowledgeError {
                    file: "categories.json".into(),
                    message: format!("synonym {syn:?} points at unknown label {canon:?}"),
                });
            }
        }
        let skills: SkillFile = serde_json::from_str(SKILLS).map_err(|e| KnowledgeError {
            file: "skills.json".into(),
            message: e.to_string(),
        })?;
        let k = Knowledge {
            templates,
            categories,
            skills: skills.skills,
            skill_map: skills.actions,
        };
        // Every template action has a skill, with parameters that exist.
        for (t, d) in &k.templates {
            for a in &d.actions {
                let spec = k
                    .skill_map
                    .get(a.name.as_str())
                    .ok_or_else(|| KnowledgeError {
                        file: "skills.json".into(),
                        message: format!("action {} of templates/{t}.pddl has no skill", a.name),
                    })?;
                if !k.skills.contains(&spec.skill) {
                    return Err(KnowledgeError {
                        file: "skills.json".into(),
                        message: format!("action {} maps to unknown skill {}", a.name, spec.skill),
                    });
                }
                for p in [&spec.target, &spec.part, &spec.pose].into_iter().flatten() {
                    if !a.params.iter().any(|x| x.name.is(p)) {
                        return Err(KnowledgeError {
                            file: "skills.json".into(),
                            message: format!("action {} has no parameter ?{p}", a.name),
                        });
                    }
                }
            }
        }
        Ok(k)
    }

    /// A template action by template and action name.
    pub fn action(&self, template: &str, name: &str) -> Option<&Action> {
        self.templates
            .get(template)?
            .actions
            .iter()
            .find(|a| a.name.is(name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_knowledge_parses_and_is_consistent() {
        let k = Knowledge::get().expect("knowledge");
        assert_eq!(k.templates.len(), 8);
        assert!(k.action("control", "remote-on").is_some());
        assert!(k.action("control", "no-such").is_none());
        assert_eq!(k.skill_map["pull-open"].skill, Skill::Pull);
        assert_eq!(k.skill_map["navigate"].skill, "navigate");
        // skills.json lists exactly the Q5 primitives of the enum, in order.
        assert_eq!(k.skills, Skill::ALL);
        assert_eq!(
            k.categories.categories["remote"].pddl_type,
            ObjectType::Portable
        );
        assert_eq!(k.categories.synonyms["refrigerator"], "fridge");
    }
}
