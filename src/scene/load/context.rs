//! The loader's state and the checks every table's values pass: each failure is the one error
//! that names its place in the file.

use crate::scene::raw::Vec3;
use crate::scene::{SceneError, Sources, Warning, MAX_RADIANCE};
use glam::DVec3;
use std::path::Path;
use toml::Spanned;

/// A scene file being read: where it is, its text (for error locations), and what it adds up.
pub(super) struct Loader<'a> {
    pub(super) file: &'a Path,
    pub(super) text: &'a str,
    pub(super) base_dir: &'a Path,
    pub(super) warnings: Vec<Warning>,
    pub(super) sources: Sources,
    /// The glTF files `[[imports]]` read so far.
    pub(super) imports: crate::scene::gltf::Imports,
}

/// Every step of loading fails with the one error that names the place in the file.
pub(super) type LoadResult<T> = Result<T, SceneError>;

impl<'a> Loader<'a> {
    /// A loader of the TOML `text` of `file`, whose files it names are found from `base_dir`.
    pub(super) fn new(file: &'a Path, text: &'a str, base_dir: &'a Path) -> Loader<'a> {
        let mut sources = Sources::default();
        sources.read(file, text.as_bytes());
        Loader {
            file,
            text,
            base_dir,
            warnings: Vec::new(),
            sources,
            imports: Default::default(),
        }
    }

    pub(super) fn err<T>(
        &self,
        span: std::ops::Range<usize>,
        message: impl Into<String>,
    ) -> LoadResult<T> {
        Err(SceneError::at(self.file, self.text, span, message))
    }

    /// The file a `file` key names, found from the scene's folder; an empty name refused at
    /// it, not read as the folder itself ("cannot read image : …").
    pub(super) fn named_file(&self, file: &Spanned<String>) -> LoadResult<std::path::PathBuf> {
        match file.get_ref().is_empty() {
            true => self.err(
                file.span(),
                "`file` is empty: name a file, from the scene's folder",
            ),
            false => Ok(self.base_dir.join(file.get_ref())),
        }
    }

    /// The 1-based line and column of `span`'s start.
    pub(super) fn place(&self, span: std::ops::Range<usize>) -> (usize, usize) {
        crate::scene::error::line_column(self.text, span.start)
    }

    /// Warnings of what the scene file says at `span` (a mesh, a file it names), each said once:
    /// a file imported again says nothing new.
    pub(super) fn warn_at(
        &mut self,
        span: std::ops::Range<usize>,
        texts: impl IntoIterator<Item = String>,
    ) {
        for text in texts {
            if !self.warnings.iter().any(|w| w.text == text) {
                self.warn(span.clone(), text);
            }
        }
    }

    /// A warning at where `span` begins in the file.
    pub(super) fn warn(&mut self, span: std::ops::Range<usize>, text: impl Into<String>) {
        self.warnings.push(Warning::at(self.text, span, text));
    }

    pub(super) fn finite(&self, v: &Spanned<f64>, what: &str) -> LoadResult<f64> {
        if v.get_ref().is_finite() {
            Ok(*v.get_ref())
        } else {
            self.err(v.span(), format!("{what} must be a finite number"))
        }
    }

    pub(super) fn vec3(&self, v: &Spanned<Vec3>, what: &str) -> LoadResult<DVec3> {
        let a = v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(DVec3::from_array(a.0))
        } else {
            self.err(v.span(), format!("{what} must be three finite numbers"))
        }
    }

    pub(super) fn opt_vec3(
        &self,
        v: &Option<Spanned<Vec3>>,
        what: &str,
        default: DVec3,
    ) -> LoadResult<DVec3> {
        v.as_ref().map_or(Ok(default), |v| self.vec3(v, what))
    }

    pub(super) fn non_negative(
        &self,
        v: &Option<Spanned<f64>>,
        what: &str,
        default: f64,
    ) -> LoadResult<f64> {
        let Some(v) = v else { return Ok(default) };
        let x = self.finite(v, what)?;
        if x < 0.0 {
            return self.err(v.span(), format!("{what} must not be negative"));
        }
        Ok(x)
    }

    /// A material's weight: in 0..=MAX_RADIANCE like a colour, which it scales.
    pub(super) fn coefficient(
        &self,
        v: &Option<Spanned<f64>>,
        what: &str,
        default: f64,
    ) -> LoadResult<f64> {
        let x = self.non_negative(v, what, default)?;
        if x > MAX_RADIANCE {
            let span = v.as_ref().expect("a default is in range").span();
            return self.err(span, format!("{what} must be at most {MAX_RADIANCE:e}"));
        }
        Ok(x)
    }

    pub(super) fn color(
        &self,
        v: &Option<Spanned<Vec3>>,
        what: &str,
        default: DVec3,
    ) -> LoadResult<DVec3> {
        let c = self.opt_vec3(v, what, default)?;
        if c.min_element() < 0.0 {
            return self.err(
                v.as_ref().unwrap().span(),
                format!("{what} must not be negative"),
            );
        }
        if c.max_element() > MAX_RADIANCE {
            return self.err(
                v.as_ref().unwrap().span(),
                format!("{what} must be at most {MAX_RADIANCE:e}"),
            );
        }
        Ok(c)
    }

    pub(super) fn int_in(
        &self,
        v: &Option<Spanned<i64>>,
        what: &str,
        lo: i64,
        hi: i64,
        default: u32,
    ) -> LoadResult<u32> {
        let Some(v) = v else { return Ok(default) };
        let x = *v.get_ref();
        if x < lo || x > hi {
            return self.err(v.span(), format!("{what} must be in {lo}..={hi}, not {x}"));
        }
        Ok(x as u32)
    }
}
