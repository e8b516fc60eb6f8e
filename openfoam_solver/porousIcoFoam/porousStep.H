// One porous PISO step at the current time level (runTime already advanced). Expects n, nOld,
// Ksl and Up to hold this step's values.
{
    // Old-time porosity used by the Euler ddt(n, U) and ddtCorr(n, U, phi).
    n.oldTime().primitiveFieldRef() = nOld.primitiveField();
    n.oldTime().correctBoundaryConditions();

    // Superficial inlets: U_b = u*/n_b, so that the face flux n_b U_b . Sf is u* . Sf.
    forAll(superficialInletPatches, i)
    {
        const label patchi = superficialInletPatches[i];
        const scalarField& nb = n.boundaryField()[patchi];
        U.boundaryFieldRef()[patchi] == vectorField(nb.size(), superficialInletValues[i])/nb;
    }

    // Continuity source (n - nOld)/dt of the pressure equation (SPEC section 1.2).
    const volScalarField dndt("dndt", (n - nOld)/runTime.deltaT());

    #include "UEqn.H"
    #include "pEqn.H"
    #include "porousDiagnostics.H"
}
