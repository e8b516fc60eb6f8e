// Momentum predictor of one porous PISO step (SPEC sections 1.3 and 2.3, Eq. 3.2 / 6.2):
//
//   ddt(n U) + div(phi, U) - laplacian(nu, U) [- laplacian(nuArt, U)]
//       = -n grad(p) + Ksl (Up - U)
//
// with phi the superficial flux, Euler ddt(n U) = (n U - nOld U_old)/dt (n.oldTime() holds nOld,
// set in porousIcoFoam.C before this file is included), and the drag split as chosen by
// dragTreatment. The matrix is kept for the PISO correctors (pEqn.H), so the drag source and the
// artificial viscosity enter rAU = 1/A and H.

fvVectorMatrix UEqn
(
    fvm::ddt(n, U)
  + fvm::div(phi, U)
  - fvm::laplacian(nu, U)
);

if (artViscOn)
{
    if (artViscScale == "constant")
    {
        UEqn -= fvm::laplacian
        (
            dimensionedScalar("nuArt", dimViscosity, artViscC),
            U,
            "laplacian(nuArt,U)"
        );
    }
    else
    {
        // c [m2] times |div U| [1/s], with div U from the velocity at the start of the step.
        const volScalarField nuArt
        (
            "nuArt",
            dimensionedScalar("c", dimArea, artViscC)*mag(fvc::div(fvc::flux(U.oldTime())))
        );
        UEqn -= fvm::laplacian(nuArt, U, "laplacian(nuArt,U)");
    }
}

if (implicitDrag)
{
    UEqn += fvm::Sp(Ksl, U);
    UEqn -= Ksl*Up;
}
else
{
    UEqn -= Ksl*(Up - U.oldTime());
}

if (piso.momentumPredictor())
{
    solve(UEqn == -n*fvc::grad(p));
}
