//! Log-log line plots for the benchmark reports, laid out once and drawn as SVG or as PNG. The
//! PNG uses an 8×8 bitmap font compiled in (font8x8), so it draws the same on a headless machine.

use std::fmt::Write as _;

/// One line: a name from the legend and its (x, y) points, both positive.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Panels in a grid of two columns, the legend (every series name, in colour order) and a
/// caption below.
pub struct Plot {
    pub panels: Vec<Panel>,
    pub legend: Vec<String>,
    pub caption: String,
}

const COLOURS: [[u8; 3]; 10] = [
    [0x1f, 0x77, 0xb4],
    [0xff, 0x7f, 0x0e],
    [0x2c, 0xa0, 0x2c],
    [0xd6, 0x27, 0x28],
    [0x94, 0x67, 0xbd],
    [0x8c, 0x56, 0x4b],
    [0xe3, 0x77, 0xc2],
    [0x17, 0xbe, 0xcf],
    [0xbc, 0xbd, 0x22],
    [0x7f, 0x7f, 0x7f],
];
const GREY: [u8; 3] = [0x88, 0x88, 0x88];
const INK: [u8; 3] = [0x22, 0x22, 0x22];

#[derive(Clone, Copy, PartialEq)]
enum Anchor {
    Start,
    Middle,
    End,
}

/// What a plot is made of, in pixels from the top left.
enum Mark {
    Frame {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
    },
    Line {
        points: Vec<(f64, f64)>,
        colour: [u8; 3],
        width: f64,
    },
    Dot {
        x: f64,
        y: f64,
        colour: [u8; 3],
    },
    Text {
        x: f64,
        y: f64,
        text: String,
        anchor: Anchor,
        vertical: bool,
    },
}

const PANEL_W: f64 = 440.0;
const PANEL_H: f64 = 300.0;
const MARGIN: f64 = 56.0;
const LEGEND_ROW: f64 = 18.0;

impl Plot {
    fn size(&self) -> (f64, f64) {
        let rows = self.panels.len().div_ceil(2) as f64;
        // Wide enough for the longest caption line in the PNG's 8-pixel glyphs.
        let longest = self.caption_lines().iter().map(|l| l.chars().count()).max();
        let w = (PANEL_W * self.panels.len().clamp(1, 2) as f64)
            .max(MARGIN + 8.0 * longest.unwrap_or(0) as f64 + 16.0);
        let lines = self.caption_lines().len() as f64;
        (
            w,
            PANEL_H * rows + 24.0 + LEGEND_ROW * (self.legend.len() as f64 + lines),
        )
    }

    /// The caption, a line per clause: the PNG's bitmap font cannot shrink to fit.
    fn caption_lines(&self) -> Vec<&str> {
        self.caption.split("; ").filter(|l| !l.is_empty()).collect()
    }

    fn colour(&self, name: &str) -> [u8; 3] {
        let i = self.legend.iter().position(|n| n == name).unwrap_or(0);
        COLOURS[i % COLOURS.len()]
    }

    fn marks(&self) -> Vec<Mark> {
        let mut marks = Vec::new();
        for (k, panel) in self.panels.iter().enumerate() {
            let (ox, oy) = (PANEL_W * (k % 2) as f64, PANEL_H * (k / 2) as f64);
            let points = || panel.series.iter().flat_map(|s| s.points.iter());
            let decades = |f: fn(&(f64, f64)) -> f64| {
                let logs = points().map(f).filter(|v| *v > 0.0).map(f64::log10);
                let lo = logs.clone().fold(f64::INFINITY, f64::min).floor();
                let hi = logs.fold(f64::NEG_INFINITY, f64::max).ceil();
                if lo.is_finite() {
                    (lo, hi.max(lo + 1.0))
                } else {
                    (0.0, 1.0)
                }
            };
            let (x0, x1) = decades(|p| p.0);
            let (y0, y1) = decades(|p| p.1);
            let (fx, fy, fw, fh) = (
                ox + MARGIN,
                oy + 0.6 * MARGIN,
                PANEL_W - 1.5 * MARGIN,
                PANEL_H - 1.6 * MARGIN,
            );
            let px = move |x: f64| fx + (x.log10() - x0) / (x1 - x0) * fw;
            let py = move |y: f64| fy + fh - (y.log10() - y0) / (y1 - y0) * fh;
            marks.push(text(
                ox + MARGIN,
                oy + 0.45 * MARGIN,
                &panel.title,
                Anchor::Start,
            ));
            marks.push(Mark::Frame {
                x: fx,
                y: fy,
                w: fw,
                h: fh,
            });
            for d in x0 as i32..=x1 as i32 {
                marks.push(text(
                    px(10f64.powi(d)),
                    fy + fh + 14.0,
                    &format!("1e{d}"),
                    Anchor::Middle,
                ));
            }
            marks.push(text(
                fx + fw / 2.0,
                fy + fh + 30.0,
                &panel.x_label,
                Anchor::Middle,
            ));
            for d in y0 as i32..=y1 as i32 {
                marks.push(text(
                    fx - 4.0,
                    py(10f64.powi(d)) + 4.0,
                    &format!("1e{d}"),
                    Anchor::End,
                ));
            }
            marks.push(Mark::Text {
                x: ox + 14.0,
                y: fy + fh / 2.0,
                text: panel.y_label.clone(),
                anchor: Anchor::Middle,
                vertical: true,
            });
            for series in &panel.series {
                let colour = self.colour(&series.name);
                let line: Vec<(f64, f64)> = series
                    .points
                    .iter()
                    .filter(|p| p.0 > 0.0 && p.1 > 0.0)
                    .map(|p| (px(p.0), py(p.1)))
                    .collect();
                for &(x, y) in &line {
                    marks.push(Mark::Dot { x, y, colour });
                }
                marks.push(Mark::Line {
                    points: line,
                    colour,
                    width: 1.5,
                });
            }
        }
        let ly = PANEL_H * self.panels.len().div_ceil(2) as f64 + 10.0;
        for (i, name) in self.legend.iter().enumerate() {
            let y = ly + LEGEND_ROW * i as f64;
            let colour = self.colour(name);
            marks.push(Mark::Line {
                points: vec![(MARGIN, y), (MARGIN + 24.0, y)],
                colour,
                width: 2.0,
            });
            marks.push(text(MARGIN + 30.0, y + 4.0, name, Anchor::Start));
        }
        for (i, line) in self.caption_lines().iter().enumerate() {
            let y = ly + LEGEND_ROW * (self.legend.len() + i) as f64 + 6.0;
            marks.push(text(MARGIN, y, line, Anchor::Start));
        }
        marks
    }

    pub fn svg(&self) -> String {
        let (w, h) = self.size();
        let mut s = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        );
        let hex = |c: [u8; 3]| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
        for mark in self.marks() {
            let _ = match mark {
                Mark::Frame { x, y, w, h } => writeln!(
                    s,
                    "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" fill=\"none\" stroke=\"{}\"/>",
                    hex(GREY)
                ),
                Mark::Line { points, colour, width } => {
                    let p: Vec<String> = points.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
                    writeln!(
                        s,
                        "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\"/>",
                        p.join(" "),
                        hex(colour)
                    )
                }
                Mark::Dot { x, y, colour } => {
                    writeln!(s, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"2.5\" fill=\"{}\"/>", hex(colour))
                }
                Mark::Text { x, y, text, anchor, vertical } => {
                    let a = ["start", "middle", "end"][anchor as usize];
                    let rotate = if vertical { format!(" transform=\"rotate(-90 {x:.1} {y:.1})\"") } else { String::new() };
                    writeln!(
                        s,
                        "<text x=\"{x:.1}\" y=\"{y:.1}\" text-anchor=\"{a}\"{rotate}>{}</text>",
                        text.replace('&', "&amp;").replace('<', "&lt;")
                    )
                }
            };
        }
        s + "</svg>\n"
    }

    pub fn png(&self) -> image::RgbImage {
        let (w, h) = self.size();
        let mut img = image::RgbImage::from_pixel(w as u32, h as u32, image::Rgb([255, 255, 255]));
        for mark in self.marks() {
            match mark {
                Mark::Frame { x, y, w, h } => {
                    let corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h), (x, y)];
                    polyline(&mut img, &corners, GREY, 1.0);
                }
                Mark::Line {
                    points,
                    colour,
                    width,
                } => polyline(&mut img, &points, colour, width),
                Mark::Dot { x, y, colour } => disc(&mut img, x, y, 2.5, colour),
                Mark::Text {
                    x,
                    y,
                    text,
                    anchor,
                    vertical,
                } => draw_text(&mut img, x, y, &text, anchor, vertical),
            }
        }
        img
    }
}

fn text(x: f64, y: f64, text: &str, anchor: Anchor) -> Mark {
    Mark::Text {
        x,
        y,
        text: text.to_string(),
        anchor,
        vertical: false,
    }
}

fn put(img: &mut image::RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, image::Rgb(c));
    }
}

fn disc(img: &mut image::RgbImage, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
    let n = r.ceil() as i64;
    for dy in -n..=n {
        for dx in -n..=n {
            if (dx * dx + dy * dy) as f64 <= r * r {
                put(img, cx.round() as i64 + dx, cy.round() as i64 + dy, c);
            }
        }
    }
}

/// Segments stepped a pixel at a time, each step a disc of the line's width.
fn polyline(img: &mut image::RgbImage, points: &[(f64, f64)], c: [u8; 3], width: f64) {
    for pair in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
        let steps = (x1 - x0).abs().max((y1 - y0).abs()).ceil().max(1.0) as usize;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            disc(img, x0 + t * (x1 - x0), y0 + t * (y1 - y0), width / 2.0, c);
        }
    }
}

/// 8×8 glyphs, `y` the baseline as in SVG; vertical text reads bottom to top.
fn draw_text(
    img: &mut image::RgbImage,
    x: f64,
    y: f64,
    text: &str,
    anchor: Anchor,
    vertical: bool,
) {
    let glyphs: Vec<[u8; 8]> = text
        .chars()
        .map(|c| {
            font8x8::legacy::BASIC_LEGACY
                .get(c as usize)
                .copied()
                .unwrap_or(font8x8::legacy::BASIC_LEGACY[b'?' as usize])
        })
        .collect();
    let len = 8.0 * glyphs.len() as f64;
    let shift = match anchor {
        Anchor::Start => 0.0,
        Anchor::Middle => len / 2.0,
        Anchor::End => len,
    };
    for (k, glyph) in glyphs.iter().enumerate() {
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits >> col & 1 == 0 {
                    continue;
                }
                // Along the text and across it, from the start of the line and the glyph's top.
                let along = k as f64 * 8.0 + col as f64 - shift;
                let across = row as f64 - 7.0;
                let (px, py) = if vertical {
                    (x + across, y - along)
                } else {
                    (x + along, y + across)
                };
                put(img, px.round() as i64, py.round() as i64, INK);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plot() -> Plot {
        Plot {
            panels: vec![Panel {
                title: "scene".into(),
                x_label: "seconds".into(),
                y_label: "RMSE".into(),
                series: vec![Series {
                    name: "a".into(),
                    points: vec![(0.01, 0.1), (1.0, 0.001)],
                }],
            }],
            legend: vec!["a".into()],
            caption: "caption".into(),
        }
    }

    #[test]
    fn the_png_draws_the_line_and_the_text() {
        let img = plot().png();
        let colour = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
        // The line, its dots and its legend entry in the first colour; labels in ink.
        assert!(
            colour(COLOURS[0]) > 200,
            "{} line pixels",
            colour(COLOURS[0])
        );
        assert!(colour(INK) > 200, "{} text pixels", colour(INK));
        let empty = Plot {
            panels: vec![],
            legend: vec![],
            caption: String::new(),
        }
        .png();
        assert!(empty.pixels().all(|p| p.0 == [255, 255, 255]));
    }

    #[test]
    fn a_long_caption_line_widens_the_image_to_hold_it() {
        let short = plot().png();
        assert_eq!(short.width(), PANEL_W as u32);
        let long = Plot {
            caption: "x".repeat(100),
            ..plot()
        }
        .png();
        // Its last glyph's ink lies inside the image, right of one panel's width.
        assert!(long.width() >= (MARGIN + 800.0) as u32, "{}", long.width());
        let ink_right = (0..long.height())
            .filter_map(|y| {
                (0..long.width())
                    .rev()
                    .find(|&x| long.get_pixel(x, y).0 == INK)
            })
            .max()
            .unwrap();
        assert!(ink_right > PANEL_W as u32, "{ink_right}");
    }

    #[test]
    fn the_svg_has_one_polyline_per_series_and_legend_entry() {
        let s = plot().svg();
        assert_eq!(s.matches("<polyline").count(), 2);
        assert!(s.contains(">RMSE</text>") && s.contains(">1e-3</text>"));
    }
}
