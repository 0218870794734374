fn main() {
    println!("servopt");
}
