fn main() {
    bevy::prelude::App::new()
        .add_plugins(bevy::DefaultPlugins)
        .run();
}
