//! The whole `hsv` command line with controller kind `"pid"` (see the library's docs).

fn main() -> std::process::ExitCode {
    hsv_cli::App::new()
        .controller::<hsv_example_custom_controller::PidKind>("pid")
        .run()
}
