//! Derive modelDescription.xml and the GUID of AdaptiveFeedforward from its declarations at build time.
fn main() {
    fmi::build::write_out_dir::<knuckle::controller::AdaptiveFeedforward>();
}
