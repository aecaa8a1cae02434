//! A terminal progress bar for [`super::Campaign::run`], for the command line's use.

use indicatif::{ProgressBar, ProgressStyle};

use super::Progress;

/// A progress callback drawing an indicatif bar on stderr for `total` trials, with the
/// failures so far; it finishes the bar at the last trial.
pub fn progress_bar(total: u64) -> impl Fn(Progress) + Sync {
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} trials, {msg} (eta {eta})",
    )
    .expect("the template is valid")
    .progress_chars("=> ");
    bar.set_style(style);
    move |p: Progress| {
        bar.set_position(p.done);
        bar.set_message(format!("{} failed", p.failures));
        if p.done == p.total {
            bar.finish();
        }
    }
}
