fn main() {
    println!("pontryagin: command line in progress");
}
