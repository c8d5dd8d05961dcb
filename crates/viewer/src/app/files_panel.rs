//! The problem and its files: the header (name, where it came from,
//! edited), Open/Save/Demo, Open/Save plan, the message line and the scene
//! file row; and [`FilesPanel`], the open file dialog, the typed-path
//! fallback when no dialog is available, and the unsaved-edits question.

use super::Action;
use super::shared::{ProblemDoc, Shared};
use crate::demo::DEMO_FILE_NAME;
use crate::files::{Dialog, DialogResult, FileRequest};
use eframe::egui;
use std::path::{Path, PathBuf};

/// An action that would throw unsaved edits away, waiting for the user's
/// answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Discarding {
    /// Open this problem file.
    Open(PathBuf),
    /// Choose a problem file to open.
    OpenDialog,
    /// Choose a map file to start a new problem around.
    NewFromScene,
    /// Go back to the demo problem.
    Demo,
    /// Close the app.
    Quit,
}

/// The file dialogs and the questions about them. At most one dialog is
/// open at a time; the typed-path box replaces a dialog that cannot open.
pub(crate) struct FilesPanel {
    dialog: Option<Dialog>,
    typed_path: Option<(FileRequest, String)>,
    /// The unsaved-edits question waiting for an answer.
    pub confirm: Option<Discarding>,
}

impl FilesPanel {
    /// No dialog, no question.
    pub fn new() -> Self {
        Self {
            dialog: None,
            typed_path: None,
            confirm: None,
        }
    }

    /// Whether a dialog is open (the app repaints to poll it).
    pub fn dialog_open(&self) -> bool {
        self.dialog.is_some()
    }

    /// Whether a modal (typed path, unsaved edits) takes the keyboard.
    pub fn modal_open(&self) -> bool {
        self.confirm.is_some() || self.typed_path.is_some()
    }

    /// Opens a file dialog for `request` (none if one is open), in the
    /// problem's folder (the scene's for a scene file).
    pub fn open_dialog(&mut self, request: FileRequest, doc: &ProblemDoc) {
        if self.dialog.is_some() {
            return;
        }
        let dir = match request {
            FileRequest::ChooseScene | FileRequest::NewFromScene => {
                Some(doc.problem.source.base_dir.clone())
            }
            // A problem not saved yet is saved beside its scene.
            _ => (doc.path.as_ref())
                .or(doc.problem.source.file.as_ref())
                .map(|p| doc.problem.source.base_dir.join(p))
                .and_then(|p| p.parent().map(Path::to_path_buf)),
        }
        .filter(|d| !d.as_os_str().is_empty());
        let name = match request {
            FileRequest::SaveProblemAs => Some(save_name(doc)),
            FileRequest::SavePlan => Some("plan.json".to_string()),
            FileRequest::ExportCsv => Some("plan.csv".to_string()),
            FileRequest::ExportPlan(f) => Some(format!("plan-{}.{}", f.name(), f.extension())),
            _ => None,
        };
        self.dialog = Some(Dialog::open(request, dir, name));
    }

    /// The file chosen in the dialog, once it is; a dialog that cannot open
    /// turns into the typed-path box.
    pub fn poll_dialog(&mut self) -> Option<(FileRequest, PathBuf)> {
        let d = self.dialog.as_ref()?;
        let request = d.request;
        match d.poll() {
            DialogResult::Pending => None,
            DialogResult::Cancelled => {
                self.dialog = None;
                None
            }
            DialogResult::Unavailable => {
                self.dialog = None;
                self.typed_path = Some((request, String::new()));
                None
            }
            DialogResult::Chosen(path) => {
                self.dialog = None;
                Some((request, path))
            }
        }
    }

    /// The header, the problem and plan file buttons and the message.
    pub fn ui(&mut self, ui: &mut egui::Ui, shared: &Shared, actions: &mut Vec<Action>) {
        let doc = &shared.doc;
        ui.horizontal(|ui| {
            ui.heading("quadplan");
            if doc.dirty {
                ui.label(egui::RichText::new("(edited)").color(ui.visuals().warn_fg_color));
            }
        });
        let source = &doc.problem.source;
        let maps = source.file.is_some()
            || !source.files.is_empty()
            || source.points.is_some()
            || source.octomap.is_some();
        let where_from = match &doc.path {
            Some(p) => p.display().to_string(),
            None if maps => "not saved yet".to_string(),
            None => format!("built-in demo ({DEMO_FILE_NAME})"),
        };
        ui.label(egui::RichText::new(&doc.problem.name).strong());
        ui.label(egui::RichText::new(where_from).weak().small());
        ui.horizontal_wrapped(|ui| {
            if ui.button("Open problem…").clicked() {
                actions.push(Action::Discard(Discarding::OpenDialog));
            }
            if ui.button("Save").clicked() {
                actions.push(match doc.path.clone() {
                    Some(p) => Action::FileChosen(FileRequest::SaveProblemAs, p),
                    None => Action::Dialog(FileRequest::SaveProblemAs),
                });
            }
            if ui.button("Save as…").clicked() {
                actions.push(Action::Dialog(FileRequest::SaveProblemAs));
            }
            if ui
                .button(super::NEW_FROM_SCENE)
                .on_hover_text("Open a mesh, cloud or OctoMap and place the start, goal and boxes in the 3D view (the Editor tab)")
                .clicked()
            {
                actions.push(Action::Discard(Discarding::NewFromScene));
            }
            if ui
                .button("Demo")
                .on_hover_text("Back to the built-in demo problem")
                .clicked()
            {
                actions.push(Action::Discard(Discarding::Demo));
            }
        });
        ui.horizontal_wrapped(|ui| {
            if ui.button("Open plan…").clicked() {
                actions.push(Action::Dialog(FileRequest::OpenPlan));
            }
            if ui
                .add_enabled(shared.shown.plan.is_some(), egui::Button::new("Save plan…"))
                .clicked()
            {
                actions.push(Action::Dialog(FileRequest::SavePlan));
            }
            ui.add_enabled_ui(shared.shown.plan.is_some(), |ui| {
                ui.menu_button("Save plan as…", |ui| {
                    for f in quadplan_export::Format::ALL {
                        if ui.button(f.label()).clicked() {
                            actions.push(Action::Dialog(FileRequest::ExportPlan(f)));
                            ui.close();
                        }
                    }
                })
                .response
                .on_hover_text(
                    "The shown plan for a drone's tools, from its re-simulated flight (docs/flying.md)",
                );
            });
        });
        if let Some((m, is_error)) = &shared.message {
            let color = if *is_error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().weak_text_color()
            };
            ui.add(egui::Label::new(egui::RichText::new(m).color(color)).wrap());
        }
    }

    /// The scene file row and what the scene holds.
    pub fn scene_ui(&mut self, ui: &mut egui::Ui, doc: &ProblemDoc, actions: &mut Vec<Action>) {
        ui.horizontal(|ui| {
            ui.label("Scene file:");
            let name = doc
                .problem
                .source
                .file
                .as_ref()
                .map_or_else(|| "none".to_string(), |f| f.display().to_string());
            ui.label(egui::RichText::new(name).monospace());
            if ui.button("Choose…").clicked() {
                actions.push(Action::Dialog(FileRequest::ChooseScene));
            }
            if doc.problem.source.file.is_some()
                && ui
                    .small_button("Clear")
                    .on_hover_text("No scene file")
                    .clicked()
            {
                actions.push(Action::ClearScene);
            }
        });
        ui.label(
            egui::RichText::new(scene_summary(&doc.problem.scene))
                .weak()
                .small(),
        );
        for line in doc.problem.scene.map_lines() {
            ui.label(egui::RichText::new(line).weak().small());
        }
    }

    /// The typed-path box and the unsaved-edits question, when open.
    pub fn modals_ui(&mut self, ctx: &egui::Context, actions: &mut Vec<Action>) {
        if let Some((request, text)) = &mut self.typed_path {
            let mut done = None;
            egui::Modal::new(egui::Id::unique("typed-path")).show(ctx, |ui| {
                ui.heading(request.title());
                ui.label("No file dialog is available here; type a path:");
                let r = ui.add(egui::TextEdit::singleline(text).desired_width(420.0));
                ui.horizontal(|ui| {
                    if ui.button("OK").clicked()
                        || (r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)))
                    {
                        done = Some(true);
                    }
                    if ui.button("Cancel").clicked() {
                        done = Some(false);
                    }
                });
            });
            if let Some(ok) = done {
                let (request, text) = self
                    .typed_path
                    .take()
                    .unwrap_or((FileRequest::OpenPlan, String::new()));
                if ok && !text.trim().is_empty() {
                    actions.push(Action::FileChosen(request, PathBuf::from(text.trim())));
                }
            }
        }
        if self.confirm.is_some() {
            let mut answer = None;
            egui::Modal::new(egui::Id::unique("confirm-discard")).show(ctx, |ui| {
                ui.heading("Unsaved changes");
                ui.label("The problem has edits that are not saved. Throw them away?");
                ui.horizontal(|ui| {
                    if ui.button("Discard changes").clicked() {
                        answer = Some(true);
                    }
                    if ui.button("Cancel").clicked() {
                        answer = Some(false);
                    }
                });
            });
            if let Some(a) = answer {
                actions.push(Action::AnswerConfirm(a));
            }
        }
    }
}

/// The name the Save dialog offers: the problem file's, else the scene
/// file's stem as `.toml` (a problem built around it), else the demo's.
fn save_name(doc: &ProblemDoc) -> String {
    if let Some(f) = doc.path.as_ref().and_then(|p| p.file_name()) {
        return f.to_string_lossy().into_owned();
    }
    let source = &doc.problem.source;
    let map = (source.file.as_deref())
        .or(source.octomap.as_ref().map(|o| o.path()))
        .or(source.points.as_ref().map(|p| p.from.path()));
    match map.and_then(|m| m.file_stem()) {
        Some(stem) => format!("{}.toml", stem.to_string_lossy()),
        None => DEMO_FILE_NAME.to_string(),
    }
}

/// What a scene holds, e.g. "2 obstacles: 1 box, 6,512 cloud points", and
/// its moving obstacles ("; 1 moving on a known path").
pub fn scene_summary(scene: &quadplan_core::scene::Scene) -> String {
    use quadplan_core::ObstacleShape;
    let mut counts = [0usize; 4];
    for o in scene.obstacles() {
        match &o.shape {
            ObstacleShape::Box(_) => counts[0] += 1,
            ObstacleShape::Mesh { triangles, .. } => counts[1] += triangles.len(),
            ObstacleShape::Balls { centres, .. } => counts[2] += centres.len(),
            ObstacleShape::Leaves { boxes, .. } => counts[3] += boxes.len(),
        }
    }
    let names = [
        ("box", "boxes"),
        ("mesh triangle", "mesh triangles"),
        ("cloud point", "cloud points"),
        ("map leaf", "map leaves"),
    ];
    let parts: Vec<String> = counts
        .iter()
        .zip(names)
        .filter(|(n, _)| **n > 0)
        .map(|(n, (one, many))| format!("{} {}", grouped(*n), if *n == 1 { one } else { many }))
        .collect();
    let n = scene.obstacles().len();
    let obstacles = if n == 1 { "obstacle" } else { "obstacles" };
    let fixed = if parts.is_empty() {
        format!("{n} {obstacles}")
    } else {
        format!("{n} {obstacles}: {}", parts.join(", "))
    };
    match scene.moving().len() {
        0 => fixed,
        1 => format!("{fixed}; 1 moving on a known path"),
        m => format!("{fixed}; {m} moving on known paths"),
    }
}

/// `n` with commas between groups of three digits.
fn grouped(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn save_offers_the_problem_file_else_one_named_after_its_scene() {
        let mut doc = ProblemDoc::new(crate::demo::demo_problem());
        assert_eq!(save_name(&doc), DEMO_FILE_NAME);
        let around = super::super::problem_from_scene(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems/scanned_room.pcd"),
        )
        .unwrap();
        doc = ProblemDoc::new(around);
        assert_eq!(save_name(&doc), "scanned_room.toml");
        doc.path = Some(PathBuf::from("/maps/mine.toml"));
        assert_eq!(save_name(&doc), "mine.toml");
    }

    #[test]
    fn the_scene_summary_counts_what_each_map_holds() {
        assert_eq!(grouped(7), "7");
        assert_eq!(grouped(1_064_424), "1,064,424");
        let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/problems");
        let room = quadplan_core::load_problem(&assets.join("scanned_room.toml")).unwrap();
        let points: usize = room
            .scene
            .obstacles()
            .iter()
            .map(|o| match &o.shape {
                quadplan_core::ObstacleShape::Balls { centres, .. } => centres.len(),
                _ => 0,
            })
            .sum();
        assert!(points > 1000, "{points}");
        let summary = scene_summary(&room.scene);
        assert!(
            summary.contains(&format!("{} cloud points", grouped(points))),
            "{summary}"
        );
        let pillars = quadplan_core::load_problem(&assets.join("pillars_octomap.toml")).unwrap();
        assert!(
            scene_summary(&pillars.scene).contains("map leaves"),
            "{}",
            scene_summary(&pillars.scene)
        );
        assert_eq!(
            scene_summary(&quadplan_core::scene::Scene::default()),
            "0 obstacles"
        );
        let door = quadplan_core::load_problem(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/door.toml"),
        )
        .unwrap();
        assert_eq!(
            scene_summary(&door.scene),
            "2 obstacles: 2 boxes; 1 moving on a known path"
        );
        // A cloud from a ROS 2 bag: its line names the topic and the frame.
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/maps");
        let bag = quadplan_core::Problem::from_toml_str(
            "[start]\nposition = [1.0, 1.0, 1.0]\n[goal]\nposition = [3.2, 1.0, 1.0]\n[scene]\npoints = { bag = \"wall_scans.mcap\", topic = \"/wall/f32\", radius = 0.05 }\n",
            &data.join("p.toml"),
        )
        .unwrap();
        assert_eq!(
            bag.scene.map_lines(),
            [
                "wall_scans.mcap /wall/f32: 1352 points (3 skipped as NaN or infinite) from 1 message, frame `map`"
            ]
        );
    }
}
