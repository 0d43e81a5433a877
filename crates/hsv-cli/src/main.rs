//! `hsv`: the command line of the workbench (hsv's own component kinds; see `hsv_cli::App` for a
//! binary with a user's kinds).

fn main() -> std::process::ExitCode {
    hsv_cli::App::new().run()
}
