//! The parameter editor, generated from a module's [`ParamDescriptor`]s:
//! one row per parameter (name, value field, unit, "?"), validated as the
//! user types, every error shown next to its field.

use eframe::egui;
use quadplan_core::{ParamDescriptor, ParamError, ParamKind, ParamValues};

/// The text of each parameter's field, as typed.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamEditor {
    /// The module's parameters.
    pub descriptors: Vec<ParamDescriptor>,
    /// One text per descriptor.
    pub texts: Vec<String>,
    /// The parameter whose description is unfolded, if any.
    pub help: Option<usize>,
}

/// How a value is written into its field.
pub fn format_value(d: &ParamDescriptor, v: f64) -> String {
    match d.kind {
        ParamKind::Bool => (v != 0.0).to_string(),
        ParamKind::Integer => format!("{}", v as i64),
        ParamKind::Real => format!("{v:?}"),
    }
}

impl ParamEditor {
    /// Every parameter at its default.
    pub fn new(descriptors: Vec<ParamDescriptor>) -> Self {
        let texts = descriptors
            .iter()
            .map(|d| format_value(d, d.default))
            .collect();
        Self {
            descriptors,
            texts,
            help: None,
        }
    }

    /// Each field's error, if its text is not a valid value.
    pub fn field_errors(&self) -> Vec<Option<String>> {
        self.descriptors
            .iter()
            .zip(&self.texts)
            .map(|(d, t)| d.parse(t).err())
            .collect()
    }

    /// The values, or every error at once.
    pub fn values(&self) -> Result<ParamValues, Vec<ParamError>> {
        let mut values = ParamValues::default();
        let mut errors = Vec::new();
        for (d, t) in self.descriptors.iter().zip(&self.texts) {
            match d.parse(t) {
                Ok(v) => {
                    values.set(&d.name, v);
                }
                Err(message) => errors.push(ParamError {
                    name: d.name.clone(),
                    message,
                }),
            }
        }
        if errors.is_empty() {
            values.validate(&self.descriptors).map(|()| values)
        } else {
            Err(errors)
        }
    }

    /// Sets the field of `name` to `text`; `false` if there is no such
    /// parameter.
    pub fn set_text(&mut self, name: &str, text: &str) -> bool {
        match self.descriptors.iter().position(|d| d.name == name) {
            Some(i) => {
                self.texts[i] = text.to_string();
                true
            }
            None => false,
        }
    }

    /// Puts every field back to its default.
    pub fn reset(&mut self) {
        *self = Self::new(std::mem::take(&mut self.descriptors));
    }

    /// The editor's rows.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        if self.descriptors.is_empty() {
            ui.label("This module has no parameters.");
            return;
        }
        let errors = self.field_errors();
        egui::Grid::new(ui.scope_id().with("params"))
            .num_columns(3)
            .striped(true)
            .show(ui, |ui| {
                for (i, d) in self.descriptors.iter().enumerate() {
                    let name = if d.unit.is_empty() {
                        ui.label(&d.name)
                    } else {
                        ui.label(format!("{} ({})", d.name, d.unit))
                    };
                    let help = ui.small_button("?").on_hover_text(&d.description);
                    if help.clicked() {
                        self.help = if self.help == Some(i) { None } else { Some(i) };
                    }
                    match d.kind {
                        ParamKind::Bool => {
                            let mut on = d.parse(&self.texts[i]).unwrap_or(d.default) != 0.0;
                            if ui.checkbox(&mut on, "").labelled_by(name.id).changed() {
                                self.texts[i] = on.to_string();
                            }
                        }
                        _ => {
                            let mut edit =
                                egui::TextEdit::singleline(&mut self.texts[i]).desired_width(110.0);
                            if errors[i].is_some() {
                                edit = edit.text_color(ui.visuals().error_fg_color);
                            }
                            ui.add(edit).labelled_by(name.id);
                        }
                    }
                    ui.end_row();
                    if let Some(e) = &errors[i] {
                        ui.label("");
                        ui.label("");
                        ui.colored_label(ui.visuals().error_fg_color, e.as_str());
                        ui.end_row();
                    }
                    if self.help == Some(i) {
                        ui.label("");
                        ui.label("");
                        ui.label(
                            egui::RichText::new(format!(
                                "{} (default {}, range {} to {})",
                                d.description,
                                format_value(d, d.default),
                                format_value(d, d.min),
                                format_value(d, d.max)
                            ))
                            .weak(),
                        );
                        ui.end_row();
                    }
                }
            });
        if ui.button("Reset to defaults").clicked() {
            self.reset();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn editor() -> ParamEditor {
        ParamEditor::new(vec![
            ParamDescriptor::real("tolerance", "Gap tolerance.", "", 1e-6, 1e-12, 1.0),
            ParamDescriptor::integer("max_rounds", "Rounds.", 30, 1, 10_000),
            ParamDescriptor::flag("verbose", "Talk.", false),
        ])
    }

    #[test]
    fn defaults_are_valid_and_round_trip_through_the_fields() {
        let e = editor();
        assert_eq!(e.texts, ["1e-6", "30", "false"].map(String::from));
        let v = e.values().unwrap();
        assert_eq!(v.0["tolerance"], 1e-6);
        assert_eq!(v.0["max_rounds"], 30.0);
    }

    #[test]
    fn every_bad_field_has_its_own_error() {
        let mut e = editor();
        e.set_text("tolerance", "abc");
        e.set_text("max_rounds", "2.5");
        let errors = e.field_errors();
        assert!(errors[0].as_ref().unwrap().contains("not a number"));
        assert!(errors[1].as_ref().unwrap().contains("whole number"));
        assert!(errors[2].is_none());
        assert_eq!(e.values().unwrap_err().len(), 2);
        e.reset();
        assert!(e.values().is_ok());
    }
}
