; open_or_close: a handle opens a container, door or window, (opens H C).
; The robot stands at the handle with a free hand. Opening pulls and closing
; pushes, unless the graph's action type says otherwise (push-open,
; pull-close); the compiler keeps one opening and one closing schema.
(define (domain momagraph-open-or-close)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place)
    (hand-free ?a - agent)
    (opens ?h - item ?c - item)
    (open ?c - item)
    (closed ?c - item))
  ; pull-open (skill: pull)
  (:action pull-open
    :parameters (?h - fixed ?c - item ?p - place)
    :precondition (and (opens ?h ?c) (located ?h ?p) (at robot ?p) (hand-free robot) (closed ?c))
    :effect (and (open ?c) (not (closed ?c))))
  ; push-open (skill: push)
  (:action push-open
    :parameters (?h - fixed ?c - item ?p - place)
    :precondition (and (opens ?h ?c) (located ?h ?p) (at robot ?p) (hand-free robot) (closed ?c))
    :effect (and (open ?c) (not (closed ?c))))
  ; push-close (skill: push)
  (:action push-close
    :parameters (?h - fixed ?c - item ?p - place)
    :precondition (and (opens ?h ?c) (located ?h ?p) (at robot ?p) (hand-free robot) (open ?c))
    :effect (and (closed ?c) (not (open ?c))))
  ; pull-close (skill: pull)
  (:action pull-close
    :parameters (?h - fixed ?c - item ?p - place)
    :precondition (and (opens ?h ?c) (located ?h ?p) (at robot ?p) (hand-free robot) (open ?c))
    :effect (and (closed ?c) (not (open ?c)))))
