//! The Q5 primitive skills and skill calls built from plan steps.
//!
//! A plan step's meaning ([`StepMeaning`], from the compiler's trace and
//! `domains/skills.json`) names the compiled skill, the target node, the
//! part the hand touches and the box pose; [`SkillCall::from_step`] turns it
//! into the primitive the robot runs, with its parameters.

use momagraph_compiler::compile::{ObjectType, Skill, StepMeaning, Trace};

/// A rotation direction, seen from the front of the part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Clockwise (off, lower).
    Clockwise,
    /// Counterclockwise (on, higher).
    Counterclockwise,
}

/// One Q5 primitive skill with its parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "primitive", rename_all = "snake_case")]
pub enum Primitive {
    /// Move the base to a pose (a place's centre or a node's box).
    Navigate {
        /// The place (PDDL name) to stand at.
        place: String,
        /// Its centre, when known.
        pose: Option<[f64; 3]>,
    },
    /// Move the hand to a pose.
    Reach {
        /// Where.
        pose: [f64; 3],
    },
    /// Grasp a part or portable object.
    Grasp {
        /// The node.
        part: String,
    },
    /// Open the hand.
    Release,
    /// Press a button, switch or remote key.
    Press {
        /// The node pressed.
        part: String,
    },
    /// Rotate a knob or handle.
    Rotate {
        /// The node rotated.
        part: String,
        /// Degrees.
        angle_deg: f64,
        /// Which way.
        direction: Direction,
    },
    /// Pull a handle.
    Pull {
        /// The handle.
        part: String,
    },
    /// Push a handle or door.
    Push {
        /// The handle.
        part: String,
    },
    /// Insert the held plug into a socket.
    Insert {
        /// The device whose plug goes in.
        plug: String,
        /// The outlet or strip.
        into: String,
    },
    /// Put the held object down, or onto another.
    Place {
        /// The object placed.
        object: String,
        /// What it is placed on, if anything.
        on: Option<String>,
    },
}

/// A skill call: the primitive and the plan step it executes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SkillCall {
    /// The primitive with its parameters.
    pub primitive: Primitive,
    /// The compiled skill (`domains/skills.json`).
    pub skill: String,
    /// The action schema (`light-burner`).
    pub action: String,
    /// The affected graph node (the place, for navigation).
    pub target: Option<String>,
    /// The graph node the hand touches.
    pub part: Option<String>,
    /// The functional edge the step relies on.
    pub edge: Option<String>,
    /// A setting level the step turns to (`high`), if any.
    pub level: Option<String>,
    /// One line for people.
    pub text: String,
}

/// Why a step cannot become a skill call.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SkillError {
    /// The step names no node for a skill that needs one.
    #[error("step {action} has no {what} for skill {skill}")]
    MissingParameter {
        /// The action.
        action: String,
        /// The skill.
        skill: String,
        /// `part` or `target`.
        what: &'static str,
    },
}

impl SkillCall {
    /// The skill call that executes a plan step.
    pub fn from_step(m: &StepMeaning, trace: &Trace) -> Result<SkillCall, SkillError> {
        let need = |v: &Option<String>, what: &'static str| {
            v.clone().ok_or_else(|| SkillError::MissingParameter {
                action: m.action.clone(),
                skill: m.skill.to_string(),
                what,
            })
        };
        let level = ["to", "l", "level"].iter().find_map(|p| {
            let (_, obj) = m.bindings.iter().find(|(q, _)| q == p)?;
            let o = trace.object(obj)?;
            (o.pddl_type == ObjectType::Level)
                .then(|| o.label.clone().unwrap_or_else(|| o.name.clone()))
        });
        let off = m.action.contains("off")
            || m.action.starts_with("extinguish")
            || m.action.contains("close");
        let primitive = match m.skill {
            Skill::Navigate => Primitive::Navigate {
                place: need(&m.target, "target")?,
                pose: m.pose.as_ref().map(|p| p.center),
            },
            Skill::Grasp => Primitive::Grasp {
                part: need(&m.part, "part")?,
            },
            Skill::Press => Primitive::Press {
                part: need(&m.part, "part")?,
            },
            Skill::Rotate => Primitive::Rotate {
                part: need(&m.part, "part")?,
                angle_deg: if level.is_some() { 45.0 } else { 90.0 },
                direction: if off {
                    Direction::Clockwise
                } else {
                    Direction::Counterclockwise
                },
            },
            Skill::Pull => Primitive::Pull {
                part: need(&m.part, "part")?,
            },
            Skill::Push => Primitive::Push {
                part: need(&m.part, "part")?,
            },
            Skill::Insert => Primitive::Insert {
                plug: need(&m.target, "target")?,
                into: need(&m.part, "part")?,
            },
            Skill::Place => {
                let object = need(&m.part, "part")?;
                let on = m.target.clone().filter(|t| *t != object);
                Primitive::Place { object, on }
            }
        };
        Ok(SkillCall {
            primitive,
            skill: m.skill.to_string(),
            action: m.action.clone(),
            target: m.target.clone(),
            part: m.part.clone(),
            edge: m.edge.clone(),
            level,
            text: m.text.clone(),
        })
    }

    /// The nodes the call touches (part, then target), without places.
    pub fn touched(&self) -> Vec<String> {
        if matches!(self.primitive, Primitive::Navigate { .. }) {
            return Vec::new();
        }
        let mut v: Vec<String> = self.part.iter().cloned().collect();
        if let Some(t) = &self.target {
            if !v.contains(t) {
                v.push(t.clone());
            }
        }
        v
    }
}
