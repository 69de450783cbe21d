//! A robot with no floor plan sent to another level: it finds the lifts or stairs, reads
//! the landing's directory and takes the way up or down the board says, as a visitor
//! does. Measured on generated two-level buildings (seeds 31-34, not tuned on), with and
//! without the landings' boards, so the test fails if the directories stop carrying it
//! (fewer arrivals with them than without) or a board sends it to a false arrival.

use signnav::bench::{run_episodes, summarize, Episode};
use signnav::bt::default_tree;
use signnav::floorplan::generate::{generate, GenerateOptions};
use signnav::floorplan::{parse_floor_plan, FloorPlan};
use signnav::mission::Strategy;
use std::sync::Arc;

fn building(seed: u64) -> FloorPlan {
    let value = generate(&GenerateOptions {
        seed,
        levels: 2,
        junctions: 24,
        // What the directories are worth: with departments' name boards over their doors
        // both runs reach 35 of these 36 departments (a name board read on level 0 sends
        // the robot along as well as a directory does).
        department_boards: false,
        ..GenerateOptions::default()
    })
    .unwrap();
    parse_floor_plan(&value.to_string(), &format!("two-level-{seed}")).unwrap()
}

/// Missions from the first three route nodes of level 0 to the first three rooms and
/// departments (places with no category) of level 1.
fn cross_level_episodes(plan: &FloorPlan) -> Vec<Episode> {
    let goals: Vec<String> = plan
        .places
        .iter()
        .filter(|p| p.category.is_none() && plan.nodes[p.node].level == 1)
        .map(|p| p.name.clone())
        .take(3)
        .collect();
    let starts: Vec<usize> = plan
        .route_nodes()
        .filter(|&n| plan.nodes[n].level == 0)
        .take(3)
        .collect();
    let mut episodes = Vec::new();
    for goal in &goals {
        for &start_node in &starts {
            episodes.push(Episode {
                index: episodes.len(),
                seed: 1 + episodes.len() as u64,
                goal: goal.clone(),
                start_node,
            });
        }
    }
    episodes
}

/// The plan with the boards of its lift and stairs landings taken down (those with an up
/// or down arrow).
fn without_directories(plan: &FloorPlan) -> FloorPlan {
    let mut bare = plan.clone();
    bare.signs
        .retain(|s| s.cues.iter().all(|c| c.dir.vertical_sense() == 0));
    bare
}

#[test]
fn a_plan_less_robot_reaches_another_level_by_the_landings_directories() {
    let tree = default_tree();
    let (mut with, mut without, mut episodes_run) = (0.0, 0.0, 0);
    let (mut spl_with, mut spl_without) = (0.0, 0.0);
    for seed in 31..=34 {
        let plan = Arc::new(building(seed));
        assert!(
            plan.signs
                .iter()
                .any(|s| s.cues.iter().any(|c| c.dir.vertical_sense() != 0)),
            "seed {seed}: no landing directory"
        );
        let episodes = cross_level_episodes(&plan);
        assert_eq!(episodes.len(), 9, "seed {seed}");
        episodes_run += episodes.len();
        for (plan, total, spl) in [
            (Arc::clone(&plan), &mut with, &mut spl_with),
            (
                Arc::new(without_directories(&plan)),
                &mut without,
                &mut spl_without,
            ),
        ] {
            let reports = run_episodes(
                &plan,
                &tree,
                &episodes,
                Strategy::Mapless,
                "noisy",
                signnav::sim::Sensors::Noisy,
                900.0,
            )
            .unwrap();
            let s = summarize(
                &plan.name,
                Strategy::Mapless,
                "noisy",
                signnav::sim::Sensors::Noisy,
                &reports,
            );
            assert_eq!(s.false_arrivals, 0, "seed {seed}");
            *total += s.success_rate * episodes.len() as f64;
            *spl += s.mean_spl * episodes.len() as f64;
        }
    }
    let n = episodes_run as f64;
    let (with, without) = (with / n, without / n);
    let (spl_with, spl_without) = (spl_with / n, spl_without / n);
    // Measured on these 36 missions: success 1.000 with the directories and 0.944
    // without, SPL 0.467 and 0.519. Before boards kept a destination signed all the way
    // there it was 0.861 / 0.833 and SPL 0.415 / 0.308: now a level-0 board that names a
    // level-1 place leads to the lifts as well, so the directories add the missions the
    // level's own boards do not carry, and a directory read on the way can cost a detour
    // (the SPL of the two is within noise on 36 missions). In buildings this small a
    // robot that explores level 0 to its end still finds the stairs.
    assert!(
        with >= 0.95 && with > without,
        "with directories {with:.3}, without {without:.3}"
    );
    assert!(
        spl_with >= 0.4,
        "SPL with directories {spl_with:.3}, without {spl_without:.3}"
    );
}
