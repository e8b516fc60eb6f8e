// End-of-step diagnostics: porous continuity error, interstitial Courant number (gradp, the
// coupling gradient, is set by the last PISO corrector: couplingGradient.H).
{
    // Residual of dn/dt + div(phi) = 0 (SPEC section 1.2), scaled by dt as in continuityErrs.H.
    const volScalarField contErr(fvc::div(phi) + dndt);
    const scalar dt = runTime.deltaTValue();
    sumLocalContErr = dt*mag(contErr)().weightedAverage(mesh.V()).value();
    globalContErr = dt*contErr.weightedAverage(mesh.V()).value();

    // Co = dt |U| / dx with the interstitial velocity: face flux divided by the face porosity.
    const scalarField sumPhi
    (
        fvc::surfaceSum(mag(phi)/fvc::interpolate(n))().primitiveField()
    );
    maxCourant = 0.5*gMax(sumPhi/mesh.V().field())*dt;

    Info<< "porous continuity errors : sum local = " << sumLocalContErr
        << ", global = " << globalContErr
        << "; interstitial Courant max = " << maxCourant << endl;
}
