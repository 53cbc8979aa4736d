//! [`boxplot_svg`]: the durations of correct answers per sequence as a box plot (SVG), the
//! picture beside the ANOVA of `fls study analyze --svg`.

use std::collections::BTreeMap;

/// Linear-interpolation quantile of sorted data (numpy's default, type 7).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// An SVG box plot of `groups` (name → values in seconds): box from the first to the third quartile,
/// median line, whiskers to the furthest values within 1.5 IQR, points beyond them drawn as outliers.
pub fn boxplot_svg(groups: &BTreeMap<String, Vec<f64>>, title: &str) -> String {
    let (w, h) = (640.0_f64, 360.0_f64);
    let (left, right, top, bottom) = (64.0, 20.0, 40.0, 48.0);
    let max = groups.values().flatten().copied().fold(0.0_f64, f64::max);
    let y_max = if max > 0.0 { nice_ceiling(max) } else { 1.0 };
    let y = |v: f64| top + (h - top - bottom) * (1.0 - v / y_max);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" \
         font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>\n\
         <text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n",
        w / 2.0,
        xml_escape(title)
    );
    for i in 0..=5 {
        let v = y_max * f64::from(i) / 5.0;
        let yy = y(v);
        out += &format!(
            "<line x1=\"{left}\" x2=\"{}\" y1=\"{yy:.1}\" y2=\"{yy:.1}\" stroke=\"#e3e3e3\"/>\
             <text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>\n",
            w - right,
            left - 6.0,
            yy + 4.0,
            trim_number(v)
        );
    }
    out += &format!(
        "<text x=\"16\" y=\"{:.1}\" transform=\"rotate(-90 16 {:.1})\" text-anchor=\"middle\">duration (s)</text>\n",
        (top + h - bottom) / 2.0,
        (top + h - bottom) / 2.0
    );
    let n = groups.len().max(1) as f64;
    let slot = (w - left - right) / n;
    for (i, (name, values)) in groups.iter().enumerate() {
        let cx = left + slot * (i as f64 + 0.5);
        out += &format!(
            "<text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{} (n={})</text>\n",
            h - bottom + 20.0,
            xml_escape(name),
            values.len()
        );
        if values.is_empty() {
            continue;
        }
        let mut v = values.clone();
        v.sort_by(f64::total_cmp);
        let (q1, med, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
        let iqr = q3 - q1;
        let lo_fence = q1 - 1.5 * iqr;
        let hi_fence = q3 + 1.5 * iqr;
        let whisk_lo = v.iter().copied().find(|&x| x >= lo_fence).unwrap_or(q1);
        let whisk_hi = v.iter().rev().copied().find(|&x| x <= hi_fence).unwrap_or(q3);
        let bw = (slot * 0.4).min(80.0);
        out += &format!(
            "<line x1=\"{cx:.1}\" x2=\"{cx:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#333\"/>\n\
             <line x1=\"{:.1}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#333\"/>\n\
             <line x1=\"{:.1}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#333\"/>\n\
             <rect x=\"{:.1}\" y=\"{:.1}\" width=\"{bw:.1}\" height=\"{:.1}\" fill=\"#cfe0f5\" stroke=\"#2d5d9f\"/>\n\
             <line x1=\"{:.1}\" x2=\"{:.1}\" y1=\"{:.1}\" y2=\"{:.1}\" stroke=\"#16365f\" stroke-width=\"2\"/>\n",
            y(whisk_lo),
            y(whisk_hi),
            cx - bw / 4.0,
            cx + bw / 4.0,
            y(whisk_lo),
            y(whisk_lo),
            cx - bw / 4.0,
            cx + bw / 4.0,
            y(whisk_hi),
            y(whisk_hi),
            cx - bw / 2.0,
            y(q3),
            (y(q1) - y(q3)).max(0.5),
            cx - bw / 2.0,
            cx + bw / 2.0,
            y(med),
            y(med),
        );
        for &x in v.iter().filter(|&&x| x < lo_fence || x > hi_fence) {
            out += &format!(
                "<circle cx=\"{cx:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"none\" stroke=\"#333\"/>\n",
                y(x)
            );
        }
    }
    out += "</svg>\n";
    out
}

fn nice_ceiling(x: f64) -> f64 {
    let mag = 10f64.powf(x.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * mag >= x {
            return m * mag;
        }
    }
    10.0 * mag
}

fn trim_number(v: f64) -> String {
    let s = format!("{v:.1}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}
