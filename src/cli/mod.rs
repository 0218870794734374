//! The `servopt` command line, one file per subcommand.

pub mod robot;
