//! The trajectory CSV as a reader meets it from outside the crate.

use fls_core::Trajectory;

#[test]
fn a_csv_with_another_header_names_both_headers() {
    let e = Trajectory::read_csv("t_s,x\n1,2\n".as_bytes(), "T.csv").map(|_| ()).unwrap_err().to_string();
    assert!(e.ends_with("must be t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,state, got t_s,x"), "{e}");
}
