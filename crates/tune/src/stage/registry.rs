//! What the stage registry (`stages!` in [`super`]) derives: the checkpointed [`super::Stage`]
//! (tagged by its `kind`), the settings of one stage [`super::StageSettings`], and the
//! config's solver choice [`crate::settings::SolverSettings`] (tagged by `kind`, and so its
//! schema) with each choice's sequence of stages ([`crate::settings::SolverSettings::plan`]).
//!
//! Each stage line also makes a solver of that stage alone, started at the reference; the
//! sequence lines name stages already registered and say where each starts.

/// The registry's consumer:
///
/// ```text
/// stages! {
///     stages {
///         /// doc of the one-stage solver (the config schema's description of its kind)
///         Variant => "kind" { /// doc of its settings field
///                             field }, "checkpoint tag", Model;
///         …
///     }
///     sequences {
///         /// doc
///         Variant => "kind" { /// doc
///                             #[serde(…)] field: Type, … } => [Stage(field) from Start, …];
///         …
///     }
/// }
/// ```
///
/// `Model` implements [`super::StageModel`]; `Start` is a [`super::StartFrom`] variant,
/// `Multistart(field)` naming a `usize` field of the sequence.
macro_rules! stages {
    (
        stages {
            $(
                $(#[$attr:meta])*
                $variant:ident => $kind:literal { $(#[$fattr:meta])* $field:ident }, $tag:literal, $model:ty;
            )+
        }
        sequences {
            $(
                $(#[$qattr:meta])*
                $qvariant:ident => $qkind:literal {
                    $( $(#[$qfattr:meta])* $qfield:ident : $qty:ty ),+ $(,)?
                } => [ $( $stage:ident ( $sfield:ident ) from $from:ident $( ( $arg:ident ) )? ),+ ];
            )+
        }
    ) => {
        /// A stage between iterations, as a checkpoint holds it (tagged by `kind`).
        #[derive(Clone, serde::Serialize, serde::Deserialize)]
        #[serde(tag = "kind")]
        pub enum Stage {
            $( $(#[$attr])* #[serde(rename = $tag)] $variant(Box<$model>), )+
        }

        /// The settings of one stage of a solver's sequence.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum StageSettings {
            $( $(#[$attr])* $variant(<$model as StageModel>::Settings), )+
        }

        /// Which solver runs, tagged by `kind`: one stage alone, or a sequence of them.
        #[derive(
            Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize,
            schemars::JsonSchema,
        )]
        #[serde(tag = "kind", deny_unknown_fields)]
        pub enum SolverSettings {
            $(
                $(#[$attr])*
                #[serde(rename = $kind)]
                $variant {
                    $(#[$fattr])*
                    #[serde(default)]
                    $field: <$model as StageModel>::Settings,
                },
            )+
            $(
                $(#[$qattr])*
                #[serde(rename = $qkind)]
                $qvariant {
                    $( $(#[$qfattr])* $qfield: $qty, )+
                },
            )+
        }

        impl SolverSettings {
            /// Hands `f` the type of the settings field `key` of the solver kinds (`pso`,
            /// `polish`, `starts` …), so that a loader can name a type error inside it at
            /// its own path (serde's tagged enums report it at `solver`); `None` for a key
            /// no kind has. A key shared by several kinds has one type in all of them.
            #[allow(unreachable_patterns)] // a field shared by several kinds
            pub fn with_field_type<F: super::FieldType>(key: &str, f: F) -> Option<F::Out> {
                match key {
                    $( stringify!($field) => Some(f.of::<<$model as StageModel>::Settings>()), )+
                    $( $( stringify!($qfield) => Some(f.of::<$qty>()), )+ )+
                    _ => None,
                }
            }

            /// Name as written in configs.
            pub fn name(&self) -> &'static str {
                match self {
                    $( SolverSettings::$variant { .. } => $kind, )+
                    $( SolverSettings::$qvariant { .. } => $qkind, )+
                }
            }

            /// Its stages in order: each one's settings, where they are in the config and
            /// where it starts.
            pub fn plan(&self) -> Vec<StagePlan> {
                match self {
                    $(
                        SolverSettings::$variant { $field } => vec![StagePlan {
                            settings: StageSettings::$variant(*$field),
                            at: concat!("solver.", stringify!($field)),
                            from: StartFrom::Reference,
                        }],
                    )+
                    $(
                        #[allow(unused_variables)]
                        SolverSettings::$qvariant { $($qfield),+ } => vec![$(
                            StagePlan {
                                settings: StageSettings::$stage(*$sfield),
                                at: concat!("solver.", stringify!($sfield)),
                                from: StartFrom::$from $( (*$arg) )?,
                            }
                        ),+],
                    )+
                }
            }
        }

        impl StageSettings {
            /// Its stage's name, as the log writes it.
            pub fn name(&self) -> &'static str {
                match self {
                    $( StageSettings::$variant(_) => $kind, )+
                }
            }

            /// Every broken rule, as (field path below `at`, message).
            pub fn problems(&self, at: &str) -> Vec<(String, String)> {
                match self {
                    $( StageSettings::$variant(s) => <$model as StageModel>::problems(s, at), )+
                }
            }

            /// The size-like fields above their limits.
            pub fn limit_problems(&self, at: &str, limits: &Limits) -> Vec<Problem> {
                match self {
                    $( StageSettings::$variant(s) => <$model as StageModel>::limit_problems(s, at, limits), )+
                }
            }

            /// The stage's iteration budget.
            pub fn iterations(&self) -> u64 {
                match self {
                    $( StageSettings::$variant(s) => <$model as StageModel>::iterations(s), )+
                }
            }

            /// Most cost evaluations of the stage from `starts` points with `dims` free
            /// parameters.
            pub fn max_evaluations(&self, dims: usize, starts: usize) -> f64 {
                match self {
                    $( StageSettings::$variant(s) => <$model as StageModel>::max_evaluations(s, dims, starts), )+
                }
            }

            /// Most cost evaluations of one of its iterations.
            pub fn evaluations_per_iteration(&self, dims: usize, starts: usize) -> f64 {
                match self {
                    $( StageSettings::$variant(s) => <$model as StageModel>::evaluations_per_iteration(s, dims, starts), )+
                }
            }
        }

        impl Stage {
            /// Initialise the stage `s` configures (evaluating its first candidates).
            pub fn init(ctx: &Ctx<'_>, s: &StageSettings, start: &Start<'_>) -> Result<Self, TuneError> {
                match s {
                    $( StageSettings::$variant(s) => <$model as StageModel>::init(ctx, s, start).map(|m| Stage::$variant(Box::new(m))), )+
                }
            }

            /// One iteration. Returns true when the stage's own convergence test holds.
            pub fn step(&mut self, ctx: &Ctx<'_>) -> Result<bool, TuneError> {
                match self {
                    $( Stage::$variant(m) => m.step(ctx), )+
                }
            }

            /// The best candidate so far, in unit coordinates, and its cost.
            pub fn best(&self) -> (Vec<f64>, f64) {
                match self {
                    $( Stage::$variant(m) => m.best(), )+
                }
            }

            /// How far apart its candidates are, in unit coordinates ([`StageModel::spread`]).
            pub fn spread(&self) -> f64 {
                match self {
                    $( Stage::$variant(m) => m.spread(), )+
                }
            }

            /// Name for logs.
            pub fn name(&self) -> &'static str {
                match self {
                    $( Stage::$variant(_) => $kind, )+
                }
            }

            /// Whether this stage (read from a checkpoint) is the stage `plan` makes, over
            /// `dim` coordinates, everywhere it indexes (an error, never a panic).
            pub fn check(&self, dim: usize, plan: &StagePlan) -> Result<(), String> {
                let starts = plan.from.starts();
                #[allow(unreachable_patterns)]
                match (self, &plan.settings) {
                    $( (Stage::$variant(m), StageSettings::$variant(s)) => m.check(dim, s, starts), )+
                    (stage, s) => Err(format!(
                        "a {} stage where the solver runs {}",
                        stage.name(),
                        s.name()
                    )),
                }
            }
        }
    };
}
pub(crate) use stages;
