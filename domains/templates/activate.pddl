; activate: a button or faucet handle activates a function, (activates B X).
; What it does depends on X: a water outlet gets water on/off (rotate), a
; drain is closed/opened (press), any other device is started/stopped
; (press). The fluents (water-off X), (drain-open X), (off X) say which.
; When the goal fills a basin (water on, drain closed), the compiler gives
; turn-on-water the drain ?d as well: it needs (fills ?w ?d) and
; (drain-closed ?d) and adds (filled ?d).
(define (domain momagraph-activate)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place)
    (hand-free ?a - agent)
    (activates ?b - item ?x - item)
    (water-on ?w - item)
    (water-off ?w - item)
    (drain-open ?d - item)
    (drain-closed ?d - item)
    (fills ?w - item ?d - item)
    (filled ?d - item)
    (powered ?d - item)
    (on ?d - item)
    (off ?d - item))
  ; turn-on-water (skill: rotate)
  (:action turn-on-water
    :parameters (?h - fixed ?w - item ?p - place)
    :precondition (and (activates ?h ?w) (located ?h ?p) (at robot ?p) (hand-free robot)
                       (water-off ?w))
    :effect (and (water-on ?w) (not (water-off ?w))))
  ; turn-off-water (skill: rotate)
  (:action turn-off-water
    :parameters (?h - fixed ?w - item ?p - place)
    :precondition (and (activates ?h ?w) (located ?h ?p) (at robot ?p) (hand-free robot)
                       (water-on ?w))
    :effect (and (water-off ?w) (not (water-on ?w))))
  ; close-drain (skill: press)
  (:action close-drain
    :parameters (?b - fixed ?d - item ?p - place)
    :precondition (and (activates ?b ?d) (located ?b ?p) (at robot ?p) (hand-free robot)
                       (drain-open ?d))
    :effect (and (drain-closed ?d) (not (drain-open ?d))))
  ; open-drain (skill: press)
  (:action open-drain
    :parameters (?b - fixed ?d - item ?p - place)
    :precondition (and (activates ?b ?d) (located ?b ?p) (at robot ?p) (hand-free robot)
                       (drain-closed ?d))
    :effect (and (drain-open ?d) (not (drain-closed ?d))))
  ; press-start (skill: press)
  (:action press-start
    :parameters (?b - fixed ?d - item ?p - place)
    :precondition (and (activates ?b ?d) (located ?b ?p) (at robot ?p) (hand-free robot)
                       (powered ?d) (off ?d))
    :effect (and (on ?d) (not (off ?d))))
  ; press-stop (skill: press)
  (:action press-stop
    :parameters (?b - fixed ?d - item ?p - place)
    :precondition (and (activates ?b ?d) (located ?b ?p) (at robot ?p) (hand-free robot) (on ?d))
    :effect (and (off ?d) (not (on ?d)))))
